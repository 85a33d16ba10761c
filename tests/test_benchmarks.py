"""The SGD benchmark's torch networks compute what the numpy ones do (it checks the losses before timing)."""

import runpy
import sys
from pathlib import Path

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


SUITE_BENCH = BENCH.parent / "bench_suite.py"


def test_bench_suite_times_each_cell_and_the_total(capsys, monkeypatch):
    argv = [str(SUITE_BENCH), "--policy", "orca", "--episodes", "1", "--cells", "circle-orca-5-visible,room-sf-5"]
    monkeypatch.setattr(sys, "argv", argv)
    runpy.run_path(str(SUITE_BENCH), run_name="__main__")
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert [r[0] for r in rows[1:]] == ["| circle-orca-5-visible", "| room-sf-5", "| total (best of 1)"]
    assert float(rows[-1][1].rstrip(" |")) >= float(rows[1][1].rstrip(" |")) > 0.0
