"""`crowdplan evaluate`: JSON output, CSV rows, shortcuts, and one-line errors with exit status 2."""

import csv
import json

import pytest

from crowdplan.cli.main import main


def test_evaluate_orca_prints_json(capsys):
    assert main(["evaluate", "--policy", "orca", "--episodes", "3", "--json"]) == 0
    out = capsys.readouterr().out
    summary = json.loads(out)
    assert summary["policy"] == "orca" and summary["episodes"] == 3 and summary["phase"] == "test"
    for key in (
        "success_rate",
        "success_ci95",
        "collision_rate",
        "timeout_rate",
        "nav_time_s",
        "discomfort_frequency",
        "mean_min_separation_m",
        "mean_return",
        "path_length_m",
        "decision_time_ms",
    ):
        assert key in summary
    assert summary["success_rate"] + summary["collision_rate"] + summary["timeout_rate"] == pytest.approx(1.0)
    assert summary["decision_time_ms"] > 0


def test_evaluate_table_and_csv(capsys, tmp_path):
    path = tmp_path / "episodes.csv"
    assert main(["evaluate", "--episodes", "2", "--humans", "3", "--invisible", "--csv", str(path)]) == 0
    out = capsys.readouterr().out
    assert "success" in out and "orca" in out and "(2 test cases)" in out
    rows = list(csv.DictReader(path.open()))
    assert [r["case"] for r in rows] == ["0", "1"]
    assert {r["outcome"] for r in rows} <= {"success", "collision", "timeout"}


def test_unknown_config_key_exits_2_with_one_line_message(capsys):
    assert main(["evaluate", "--episodes", "1", "--set", "sim.n_human=3"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == "crowdplan: error: unknown config key 'sim.n_human' (did you mean 'n_humans'?)\n"


def test_impossible_scenario_exits_2(capsys):
    assert main(["evaluate", "--episodes", "1", "--humans", "50", "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crowdplan: error: cannot place 50 humans") and err.count("\n") == 1


def test_unknown_policy_exits_2(capsys):
    assert main(["evaluate", "--episodes", "1", "--policy", "rrt"]) == 2
    assert "unknown policy 'rrt'" in capsys.readouterr().err


def test_unicycle_flag_and_kinematics_mismatch(capsys):
    assert main(["evaluate", "--policy", "straight", "--unicycle", "--episodes", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["success_rate"] >= 0.0
    from crowdplan.training.checkpoint import WEIGHTS_DIR

    shipped = str(WEIGHTS_DIR / "a2cmp.safetensors")
    assert main(["evaluate", "--policy", "a2cmp", "--model", shipped, "--unicycle", "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert "trained for a holonomic robot" in err and "no --unicycle" in err and err.count("\n") == 1
    assert main(["evaluate", "--policy", "a2cmp", "--unicycle", "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert "no shipped a2cmp weights for a unicycle robot" in err and err.count("\n") == 1


def test_shield_wraps_a2cmp_and_dvl_models_and_is_refused_for_orca(capsys):
    for policy in ("a2cmp", "dvl"):
        assert main(["evaluate", "--policy", policy, "--episodes", "2", "--json", "--shield"]) == 0
        assert json.loads(capsys.readouterr().out)["episodes"] == 2
    assert main(["evaluate", "--policy", "orca", "--episodes", "1", "--shield"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("crowdplan: error: --shield needs a policy that ranks its actions")
