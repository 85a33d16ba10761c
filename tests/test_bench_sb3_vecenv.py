"""The SB3 VecEnv benchmark runs and prints one row per number of envs."""

import runpy
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_sb3_vecenv.py"


def test_bench_sb3_vecenv_quick(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(BENCH), "--quick", "--envs", "1,2", "--set", "sim.n_humans=1"])
    runpy.run_path(str(BENCH), run_name="__main__")
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if line.strip()[:1].isdigit()]
    assert [r[0] for r in rows] == ["1", "2"] and all(r[3].endswith("x") for r in rows)
