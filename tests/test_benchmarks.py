"""The SGD benchmark's torch networks compute what the numpy ones do (it checks the losses before timing)."""

import runpy
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_sgd.py"


def test_bench_sgd_runs_and_prints_one_row_per_network(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(BENCH), "--steps", "1", "--repeats", "1"])
    runpy.run_path(str(BENCH), run_name="__main__")
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and "ms" not in line]
    assert [r.split(" | ")[0] for r in rows] == [
        "| MLP 150-100-100 (dvl.ensemble = 1)",
        "| ensemble of 3 MLPs (default)",
        "| SARL attention value",
    ]


TRAINING = BENCH.parent / "bench_training.py"


def test_bench_training_quick_prints_one_row_per_algorithm_with_crowdnav_beside(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(TRAINING), "--quick"])
    runpy.run_path(str(TRAINING), run_name="__main__")
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert [r[0] for r in rows[1:]] == ["| dvl", "| sarl", "| a2cmp"]
    for r in rows[1:]:
        il, act, learn, total = (float(x) for x in r[1:5])
        assert min(il, act, learn) > 0.0 and abs(total - act - learn) < 2e-3
        assert float(r[6]) > 0.0
    assert rows[1][5] == "CADRL 0.78-0.90 s" and rows[2][7].startswith("SARL 43-69 ms")


GYM_STEP = BENCH.parent / "bench_gym_step.py"


def test_bench_gym_step_quick_prints_the_env_and_the_world_side_by_side(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(GYM_STEP), "--quick", "--repeats", "1"])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(GYM_STEP), run_name="__main__")
    assert done.value.code == 0
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert [r[0] for r in rows[1:]] == ["| gym.make env.step", "| CrowdWorld.step alone"]
    assert all(float(r[1]) > 0.0 for r in rows[1:])
