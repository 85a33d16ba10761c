"""`crowdplan evaluate --workers N --start S`: shards on Ray print what one process prints."""

import csv
import json

import pytest

from crowdplan.cli.main import main

pytest.importorskip("ray")


def _run(capsys, tmp_path, *extra):
    path = tmp_path / f"rows{len(extra)}.csv"
    assert main(["evaluate", "--policy", "orca", "--episodes", "5", "--json", "--csv", str(path), *extra]) == 0
    summary = json.loads(capsys.readouterr().out)
    summary.pop("decision_time_ms")
    return summary, list(csv.DictReader(path.open()))


@pytest.mark.slow
def test_two_workers_print_the_single_process_summary_and_rows(capsys, tmp_path):
    one = _run(capsys, tmp_path)
    two = _run(capsys, tmp_path, "--workers", "2")
    assert one == two and [r["case"] for r in two[1]] == ["0", "1", "2", "3", "4"]


def test_start_and_bad_shards(capsys, tmp_path):
    _, rows = _run(capsys, tmp_path, "--start", "7")
    assert [r["case"] for r in rows] == ["7", "8", "9", "10", "11"]
    for extra, message in [(["--workers", "0"], "--workers"), (["--start", "-2"], "--start")]:
        with pytest.raises(SystemExit) as stop:
            main(["evaluate", "--episodes", "2", *extra])
        assert stop.value.code == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1
    assert main(["evaluate", "--policy", "a2cmp", "--sample", "--episodes", "2", "--workers", "2"]) == 2
    assert "cannot be split" in capsys.readouterr().err
