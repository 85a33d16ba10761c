"""The benchmark suite: fixed cells covering its axes, their configs, results as JSON and Markdown, one-line errors."""

import json

import pytest

from crowdplan.cli.main import main
from crowdplan.config import load_config
from crowdplan.evaluation.benchmark import (
    CELLS,
    SUITE,
    BenchmarkError,
    cell_config,
    describe,
    run_benchmark,
    select_cells,
    to_markdown,
    variant_settings,
)
from crowdplan.policies.straight import StraightLinePolicy


def test_the_matrix_covers_the_issues_required_cells():
    assert 12 <= len(CELLS) <= 20
    doorway = cell_config(load_config(), "corridor-sf-5")
    assert doorway.world.scene == "corridor" and doorway.world.human_models == ("social_force",)
    crowd = cell_config(load_config(), "circle-orca-20-invisible")
    assert crowd.sim.n_humans == 20 and not crowd.sim.robot_visible
    assert cell_config(load_config(), "room-sf-5").world.has_obstacles


def test_the_cells_cover_every_axis_of_the_suite():
    axes = [describe(cell_config(load_config(), c)) for c in CELLS]
    assert {a["robot_visible"] for a in axes} == {True, False}
    assert {a["humans"] for a in axes} >= {5, 10, 20}
    models = {a["models"] for a in axes}
    for model in ("orca", "social_force", "constant_velocity", "standing", "replay"):
        assert model in models
    assert any("+" in m for m in models) and any("groups" in m for m in models)
    assert {a["scene"] for a in axes} == {"circle", "square", "corridor", "room", "random_obstacles"}
    assert SUITE == "crowdplan-suite-v1"


def test_cells_start_from_the_users_config_but_set_their_own_world():
    base = load_config(None, ["sim.kinematics=unicycle", "world.scene=room"])
    cfg = cell_config(base, "circle-orca-5-visible")
    assert cfg.sim.kinematics == "unicycle" and cfg.world.scene == "open"


def test_a_run_under_other_world_settings_is_a_variant_that_names_them():
    assert variant_settings(load_config(), list(CELLS)) == []
    # The cells set the crowd size and replace [world]; training sections never reach a cell.
    unseen = load_config(None, ["sim.n_humans=7", "world.scene=room", "dvl.ensemble=1"])
    assert variant_settings(unseen, list(CELLS)) == []
    base = load_config(None, ["sim.kinematics=unicycle", "orca.time_horizon_s=3"])
    assert variant_settings(base, ["circle-sf-5"]) == ["orca.time_horizon_s=3.0", 'sim.kinematics="unicycle"']
    result = run_benchmark(base, lambda cfg: StraightLinePolicy(), ["circle-orca-5-visible"], 1)
    assert result["variant"] == ["orca.time_horizon_s=3.0", 'sim.kinematics="unicycle"']
    assert "A variant of the suite: every cell with `orca.time_horizon_s=3.0`" in to_markdown("straight", result)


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
    assert data["suite"] == SUITE and data["episodes_per_cell"] == 2 and data["policy"] == "straight"
    assert (
        data["command"] == "crowdplan benchmark --policy straight --episodes 2 --cells circle-orca-5-visible,room-sf-5"
    )
    for key in ("success_rate", "collision_rate", "min_separation_m", "intrusion_share", "path_irregularity_rad"):
        assert data["cells"]["room-sf-5"][key] == result["cells"]["room-sf-5"][key]
    assert data["cells"]["room-sf-5"]["obstacle_collision_rate"] == 1.0  # the table, not a human
    assert data["cells"]["room-sf-5"]["nav_time_s"] is None  # no success: strict JSON null, not NaN
    assert data["means"]["success_rate"] == result["mean_success"] == data["mean_success"]
    assert "| room-sf-5 | 0.00 [0.00, 0.66] | 1.00 (1.00) |" in (tmp_path / "out" / "straight.md").read_text()
    assert "mean success over 2 cells" in capsys.readouterr().out


def test_cli_errors_are_one_line(tmp_path, capsys):
    assert main(["benchmark", "--cells", "nope"]) == 2
    (tmp_path / "file").write_text("x")
    assert (
        main(["benchmark", "--cells", "circle-orca-5-visible", "--episodes", "1", "--out", str(tmp_path / "file")]) == 2
    )
    assert main(["benchmark", "--md", str(tmp_path / "board.md")]) == 2  # --md belongs to --table
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("crowdplan: error: ") for line in err)
    assert "--md and --check go with --table DIR" in err[2]


def test_a_plugin_policy_gets_a_file_name_of_its_own(tmp_path):
    plugin = "examples/my_policy.py:make"
    args = ["benchmark", "--policy", plugin, "--cells", "circle-orca-5-visible", "--episodes", "1"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    assert (tmp_path / "examples_my_policy.py_make.json").is_file()
    assert main([*args, "--label", "cautious", "--out", str(tmp_path)]) == 0
    assert json.loads((tmp_path / "cautious.json").read_text())["policy"] == "cautious"


def test_the_shield_removes_the_robust_planners_wall_collisions_in_the_doorway_and_its_command_says_so(
    tmp_path, capsys
):
    from crowdplan.policies.registry import make_policy
    from crowdplan.policies.shield import Shielded

    def plain(cfg):
        return make_policy("a2cmp_robust", cfg)

    cells = ["corridor-orca-5"]
    without = run_benchmark(load_config(), plain, cells, 10)["cells"]["corridor-orca-5"]
    shielded = run_benchmark(load_config(), lambda cfg: Shielded(plain(cfg)), cells, 10)["cells"]["corridor-orca-5"]
    # walls are certain, so none is hit behind the shield; humans may still turn into the robot
    assert without["obstacle_collision_rate"] > 0.0 and shielded["obstacle_collision_rate"] == 0.0
    assert shielded["collision_rate"] < without["collision_rate"]  # 4 of the first 10, then 1
    args = ["benchmark", "--policy", "a2cmp_robust", "--cells", "corridor-orca-5", "--episodes", "1", "--shield"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "a2cmp_robust.json").read_text())
    assert data["command"] == "crowdplan benchmark --policy a2cmp_robust --episodes 1 --cells corridor-orca-5 --shield"
    assert main(["benchmark", "--policy", "orca", "--cells", "corridor-orca-5", "--episodes", "1", "--shield"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--shield needs a policy that ranks its actions" in err[0]
