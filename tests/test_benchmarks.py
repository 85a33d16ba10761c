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
