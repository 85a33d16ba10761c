"""The benchmark skeleton: fixed cells, their configs, results as JSON and Markdown, one-line errors."""

import json

import pytest

from crowdplan.cli.main import main
from crowdplan.config import load_config
from crowdplan.evaluation.benchmark import CELLS, BenchmarkError, cell_config, run_benchmark, select_cells
from crowdplan.policies.straight import StraightLinePolicy


def test_the_matrix_covers_the_issues_required_cells():
    assert 12 <= len(CELLS) <= 20
    doorway = cell_config(load_config(), "corridor-sf-5")
    assert doorway.world.scene == "corridor" and doorway.world.human_models == ("social_force",)
    crowd = cell_config(load_config(), "circle-orca-20-invisible")
    assert crowd.sim.n_humans == 20 and not crowd.sim.robot_visible
    assert cell_config(load_config(), "room-sf-5").world.has_obstacles


def test_cells_start_from_the_users_config_but_set_their_own_world():
    base = load_config(None, ["sim.kinematics=unicycle", "world.scene=room"])
    cfg = cell_config(base, "circle-orca-5-visible")
    assert cfg.sim.kinematics == "unicycle" and cfg.world.scene == "open"


def test_select_cells_keeps_the_suite_order_and_rejects_unknown_names():
    assert select_cells("room-sf-5, circle-orca-5-visible") == ["circle-orca-5-visible", "room-sf-5"]
    assert select_cells(None) == list(CELLS)
    with pytest.raises(BenchmarkError, match="unknown benchmark cell 'nope'; the cells are: circle-orca-5-visible"):
        select_cells("nope")


def test_run_and_write_two_cells(tmp_path, capsys):
    result = run_benchmark(load_config(), lambda cfg: StraightLinePolicy(), ["circle-orca-5-visible", "room-sf-5"], 2)
    assert list(result["cells"]) == ["circle-orca-5-visible", "room-sf-5"]
    # The straight line drives into the room's table on the robot's line: every room case is a collision.
    assert result["cells"]["room-sf-5"]["collision_rate"] == 1.0
    code = main(
        [
            "benchmark",
            "--policy",
            "straight",
            "--cells",
            "circle-orca-5-visible,room-sf-5",
            "--episodes",
            "2",
            "--out",
            str(tmp_path / "out"),
        ]
    )
    assert code == 0
    data = json.loads((tmp_path / "out" / "straight.json").read_text())
    assert data["cells"] == json.loads(json.dumps(result["cells"]))
    assert "| room-sf-5 | 0.000 | 1.000 |" in (tmp_path / "out" / "straight.md").read_text()
    assert "mean success over 2 cells" in capsys.readouterr().out


def test_cli_errors_are_one_line(tmp_path, capsys):
    assert main(["benchmark", "--cells", "nope"]) == 2
    (tmp_path / "file").write_text("x")
    assert (
        main(["benchmark", "--cells", "circle-orca-5-visible", "--episodes", "1", "--out", str(tmp_path / "file")]) == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("crowdplan: error: ") for line in err)
