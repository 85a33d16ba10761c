"""`crowdplan benchmark --workers N`: the cells as Ray tasks give the rows of one process."""

import json

import pytest

from crowdplan.cli.main import main

pytest.importorskip("ray")

CELLS = "circle-orca-5-invisible,room-sf-5"


def _run(tmp_path, name, *extra):
    args = ["benchmark", "--policy", "a2cmp_attention", "--cells", CELLS, "--episodes", "2", "--out"]
    assert main([*args, str(tmp_path / name), *extra]) == 0
    data = json.loads((tmp_path / name / "a2cmp_attention.json").read_text())
    for row in data["cells"].values():
        assert row.pop("seconds") > 0
    return data


@pytest.mark.slow
def test_two_workers_write_the_rows_and_means_of_one_process(tmp_path):
    one, two = _run(tmp_path, "one"), _run(tmp_path, "two", "--workers", "2")
    assert list(two["cells"]) == CELLS.split(",")  # the suite's order, whichever task ended first
    assert two["cells"] == one["cells"] and two["means"]["success_rate"] == one["means"]["success_rate"]
    assert (one["workers"], two["workers"]) == (1, 2) and two["command"] == one["command"]  # same numbers
    assert two["wall_seconds"] > 0


def test_a_bad_model_is_one_line_before_any_task_starts(tmp_path, capsys):
    args = ["benchmark", "--policy", "a2cmp", "--model", str(tmp_path / "nope"), "--cells", CELLS, "--workers", "2"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not exist" in err
