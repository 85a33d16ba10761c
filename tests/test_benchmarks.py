"""The SGD benchmark's torch networks compute what the numpy ones do (it checks the losses before timing)."""

import hashlib
import json
import re
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_sgd.py"


def table_rows(out: str) -> list[list[str]]:
    """The Markdown table rows a benchmark printed, split at " | " (the first cell keeps its "| ")."""
    return [line.split(" | ") for line in out.splitlines() if line.startswith("| ")]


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
    rows = table_rows(capsys.readouterr().out)
    assert [r[0] for r in rows[1:]] == ["| dvl", "| dvl, --workers 2", "| sarl", "| a2cmp", "| a2cmp, act_batch 1"]
    for r in rows[1:]:
        il, act, learn, total = (float(x) for x in r[1:5])
        assert min(il, act, learn) > 0.0 and abs(total - act - learn) < 2e-3
        assert float(r[6]) > 0.0
    assert rows[1][5] == "CADRL 0.78-0.90 s" and rows[3][7].startswith("SARL 43-69 ms")


SWEEP = BENCH.parent / "bench_sweep.py"


@pytest.mark.slow
def test_bench_sweep_times_both_ways_and_compares_their_summaries(tmp_path, capsys, monkeypatch):
    pytest.importorskip("ray")
    sweep = tmp_path / "orca.toml"  # nothing to train: the benchmark's own work, not a training, is tested
    sweep.write_text('config = "quick"\nseeds = [0, 1]\n[evaluate]\npolicies = ["orca"]\nepisodes = 2\n')
    monkeypatch.setattr(sys, "argv", [str(SWEEP), str(sweep), "--workers", "2"])
    runpy.run_path(str(SWEEP), run_name="__main__")
    out = capsys.readouterr().out
    assert "serial run 1:" in out and "ray run 1:" in out
    row = [line for line in out.splitlines() if line.startswith("| ") and "workers" not in line][-1].split(" | ")
    serial, ray, ratio = float(row[2]), float(row[3]), float(row[4])
    assert serial > 0 and ray > 0 and row[5] == "True |"
    half = 0.05  # the times are printed to 0.1 s, the ratio from the unrounded times
    assert (ray - half) / (serial + half) - 0.01 <= ratio <= (ray + half) / (serial - half) + 0.01


PPO_CURVES = BENCH.parent / "ppo_curves.py"


def test_ppo_curves_plots_each_curve_and_refuses_an_empty_file(tmp_path, monkeypatch):
    curve = tmp_path / "curve.jsonl"
    rows = [{"timesteps": t, "success_rate": s, "collision_rate": 1 - s} for t, s in ((50_000, 0.1), (100_000, 0.6))]
    curve.write_text("".join(json.dumps(r) + "\n" for r in rows))
    out = tmp_path / "curves.png"
    monkeypatch.setattr(
        sys, "argv", [str(PPO_CURVES), "--curve", "a", str(curve), "--curve", "b", str(curve), "--out", str(out)]
    )
    runpy.run_path(str(PPO_CURVES), run_name="__main__")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (tmp_path / "empty.jsonl").write_text("")
    monkeypatch.setattr(
        sys, "argv", [str(PPO_CURVES), "--curve", "a", str(tmp_path / "empty.jsonl"), "--out", str(out)]
    )
    with pytest.raises(SystemExit, match="no curve points"):
        runpy.run_path(str(PPO_CURVES), run_name="__main__")


SUITE_BENCH = BENCH.parent / "bench_suite.py"


def test_bench_suite_times_each_cell_and_the_total(capsys, monkeypatch):
    argv = [str(SUITE_BENCH), "--policy", "orca", "--episodes", "1", "--cells", "circle-orca-5-visible,room-sf-5"]
    monkeypatch.setattr(sys, "argv", argv)
    runpy.run_path(str(SUITE_BENCH), run_name="__main__")
    rows = table_rows(capsys.readouterr().out)
    assert [r[0] for r in rows[1:]] == ["| circle-orca-5-visible", "| room-sf-5", "| total (best of 1)"]
    assert float(rows[-1][1].rstrip(" |")) >= float(rows[1][1].rstrip(" |")) >= 0.0  # 0.1 s resolution


@pytest.mark.slow
def test_bench_suite_times_one_process_against_ray_workers_with_the_same_rows(capsys, monkeypatch):
    pytest.importorskip("ray")
    cells = "circle-orca-5-visible,room-sf-5"
    argv = [str(SUITE_BENCH), "--policy", "a2cmp_attention", "--episodes", "1", "--cells", cells, "--workers", "1,2"]
    monkeypatch.setattr(sys, "argv", argv)
    runpy.run_path(str(SUITE_BENCH), run_name="__main__")
    out = capsys.readouterr().out
    assert "| workers | wall s (best) | cells' seconds summed | rows as one process |" in out
    rows = [r for r in table_rows(out) if r[0] in ("| 1", "| 2")]
    assert [r[0] for r in rows] == ["| 1", "| 2"] and all(r[3] == "yes |" for r in rows)


GYM_STEP = BENCH.parent / "bench_gym_step.py"


def test_bench_gym_step_quick_prints_the_env_and_the_world_side_by_side(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(GYM_STEP), "--quick", "--repeats", "1"])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(GYM_STEP), run_name="__main__")
    assert done.value.code == 0
    rows = table_rows(capsys.readouterr().out)
    assert [r[0] for r in rows[1:]] == ["| gym.make env.step", "| CrowdWorld.step alone"]
    assert all(float(r[1]) > 0.0 for r in rows[1:])


@pytest.mark.parametrize("script", ["bench_experience_updates.py", "bench_imitation.py"])
def test_the_numpy_path_benchmarks_time_both_paths_and_check_they_agree(capsys, monkeypatch, script):
    path = BENCH.parent / script
    monkeypatch.setattr(sys, "argv", [str(path), "--quick"])
    runpy.run_path(str(path), run_name="__main__")
    out = capsys.readouterr().out
    rows = table_rows(out)
    assert [r[0] for r in rows[1:]] == ["| torch", "| numpy"]
    assert all(float(r[1]) > 0.0 for r in rows[1:])
    gap = float(out.rsplit(":", 1)[1])
    assert 0.0 <= gap < 1e-4


DENORMALS = BENCH.parent / "bench_denormals.py"


def test_bench_denormals_times_the_sgd_step_both_ways_and_finds_the_same_weights(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(DENORMALS), "--quick"])
    runpy.run_path(str(DENORMALS), run_name="__main__")
    rows = table_rows(capsys.readouterr().out)[1:]
    assert len(rows) == 4 and all(r[-1] == "yes |" for r in rows)
    assert all(float(r[2]) > 0.0 and float(r[3]) > 0.0 for r in rows)
    killed = [float(r[1].rstrip("%")) for r in rows]
    assert killed[1] > killed[0] and killed[3] > killed[2]  # killing units leaves more subnormal momentum


EDGES = BENCH.parent / "map_aware_edges.py"


def test_map_aware_edges_prints_both_edge_forms_for_each_cell(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["map_aware_edges.py", "--episodes", "1", "--cells", "corridor-sf-5"])
    runpy.run_path(str(EDGES), run_name="__main__")
    out = capsys.readouterr().out
    assert "| cell | edge radius 0.0 m | edge radius 0.3 m |" in out
    assert out.count("| corridor-sf-5 |") == 1


CORES = BENCH.parent / "bench_cores.py"


@pytest.mark.slow
def test_bench_cores_times_each_workload_alone_and_in_pairs(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(CORES), "--seconds", "0.2", "--repeats", "1"])
    runpy.run_path(str(CORES), run_name="__main__")
    rows = table_rows(capsys.readouterr().out)[1:]
    assert [r[0] for r in rows] == ["| python", "| matmul", "| dvl step"]
    for r in rows:
        alone, pair, slowdown = float(r[1]), float(r[2]), float(r[3].rstrip(" |"))
        half = 0.005  # the times are printed to 0.01 s, the slowdown from the unrounded times
        assert alone > 0 and pair > 0
        assert (pair - half) / (alone + half) - 0.01 <= slowdown <= (pair + half) / (alone - half) + 0.01


REPLAY = BENCH.parent / "eth_ucy_replay.py"


def test_eth_ucy_replay_prints_one_row_per_policy_and_one_column_per_file(tmp_path, capsys, monkeypatch):
    from importlib import resources

    example = (resources.files("crowdplan") / "data" / "eth_ucy_example.txt").read_text()
    for name in ("a", "b"):  # two "recordings": the shipped example, and the same walkers 30 m away
        shift = 30.0 if name == "b" else 0.0
        rows = [line.split() for line in example.splitlines() if line.strip() and not line.startswith("#")]
        (tmp_path / f"{name}.txt").write_text(
            "".join(f"{f} {i} {float(x) + shift} {float(y) + shift}\n" for f, i, x, y in rows)
        )
    md = tmp_path / "out" / "replay.md"
    md.parent.mkdir()
    argv = [str(REPLAY), "--data", str(tmp_path), "--episodes", "2", "--policies", "straight,orca", "--md", str(md)]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(REPLAY), run_name="__main__")
    assert done.value.code == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert lines[0] == "| policy | a | b | mean success |"
    straight, orca = (line.split(" | ") for line in lines[1:])
    assert straight[0] == "| straight" and orca[0] == "| orca"
    # Centred, the far copy replays the same crowd as the original: both block the straight line (uncentred,
    # the copy 30 m away would leave it free).
    assert straight[1] == straight[2] and straight[2].startswith("0.00 (1.00")
    written = md.read_text()
    assert written.startswith("<!-- Generated by `python benchmarks/eth_ucy_replay.py --data DIR --episodes 2")
    assert f"--data {tmp_path}" not in written and lines[2] in written
    digest = hashlib.sha256((tmp_path / "a.txt").read_bytes()).hexdigest()[:12]
    assert f"`a.txt` (sha256 {digest})" in written and "`b.txt` (sha256 " in written


def test_eth_ucy_replay_without_files_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(REPLAY), "--data", str(tmp_path)])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(REPLAY), run_name="__main__")
    assert done.value.code == 2 and "no *.txt file" in capsys.readouterr().err


def test_eth_ucy_replay_refuses_an_unwritable_table_before_it_runs(tmp_path, capsys, monkeypatch):
    (tmp_path / "a.txt").write_text("0 1 0.0 3.0\n10 1 0.4 3.0\n")
    argv = [str(REPLAY), "--data", str(tmp_path), "--md", str(tmp_path / "missing" / "t.md")]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(REPLAY), run_name="__main__")
    captured = capsys.readouterr()
    assert done.value.code == 2 and "cannot write" in captured.err and captured.out == ""
    assert len(captured.err.strip().splitlines()) == 1


def test_eth_ucy_replay_replays_a_scene_as_it_happened(tmp_path, capsys, monkeypatch):
    from importlib import resources

    (tmp_path / "a.txt").write_text((resources.files("crowdplan") / "data" / "eth_ucy_example.txt").read_text())
    argv = [str(REPLAY), "--data", str(tmp_path), "--scene", "--episodes", "2", "--policies", "straight"]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(REPLAY), run_name="__main__")
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("Each recording as it happened, at most 80 pedestrians a window, 2 test cases per file")
    assert [line.split(" | ")[0] for line in out.splitlines() if line.startswith("| ")] == ["| policy", "| straight"]


def test_eth_ucy_replay_applies_settings_to_every_column_and_names_them(tmp_path, capsys, monkeypatch):
    from importlib import resources

    (tmp_path / "a.txt").write_text((resources.files("crowdplan") / "data" / "eth_ucy_example.txt").read_text())
    base = [str(REPLAY), "--data", str(tmp_path), "--episodes", "2", "--policies", "a2cmp_robust"]
    monkeypatch.setattr(sys, "argv", [*base, "--set", "sim.kinematics=unicycle"])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(REPLAY), run_name="__main__")
    assert done.value.code == 0  # a2cmp_robust in a unicycle world: the unicycle weights (holonomic ones refuse)
    assert capsys.readouterr().out.startswith("10 replayed walkers, `sim.kinematics=unicycle`, 2 test cases")
    monkeypatch.setattr(sys, "argv", [*base, "--set", "sim.kinematic=unicycle"])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(REPLAY), run_name="__main__")
    err = capsys.readouterr().err
    assert done.value.code == 2 and err.startswith("eth_ucy_replay: ") and len(err.strip().splitlines()) == 1


SHIELD = BENCH.parent / "shield_horizon.py"


def test_shield_horizon_prints_a_row_per_horizon(capsys, monkeypatch):
    argv = [str(SHIELD), "--horizons", "1,4", "--suite-cases", "1", "--crowd-cases", "1"]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(SHIELD), run_name="__main__")
    assert done.value.code == 0
    rows = table_rows(capsys.readouterr().out)
    assert rows[0][:3] == ["| horizon (steps)", "suite mean", "crowds mean"] and [r[0] for r in rows[1:]] == [
        "| 1",
        "| 4",
    ]
    assert all(0.0 <= float(v) <= 1.0 for r in rows[1:] for v in r[1:3])


def test_shield_horizon_refuses_a_horizon_of_no_steps(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(SHIELD), "--horizons", "0,2"])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(SHIELD), run_name="__main__")
    assert done.value.code == 2 and "expected positive whole numbers of steps" in capsys.readouterr().err


JAMS = BENCH.parent / "doorway_jams.py"


def test_doorway_jams_prints_a_row_per_robot_and_refuses_an_unknown_cell(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(JAMS), "--episodes", "2"])
    with pytest.raises(SystemExit) as done:
        runpy.run_path(str(JAMS), run_name="__main__")
    assert done.value.code == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert rows[0].startswith("| robot in corridor-sf-5 |") and len(rows) == 1 + 3
    for line in rows[1:]:  # jammed out of at most the 2 episodes, of which only long ones count
        jams, long = re.search(r"\| (\d+) of (\d+) \|$", line).groups()
        assert 0 <= int(jams) <= int(long) <= 2
    for cell in ("doorway", "corridor-sf-5,room-sf-5"):
        monkeypatch.setattr(sys, "argv", [str(JAMS), "--cell", cell])
        with pytest.raises(SystemExit) as done:
            runpy.run_path(str(JAMS), run_name="__main__")
        err = capsys.readouterr().err
        assert done.value.code == 2 and err.startswith("doorway_jams: ") and len(err.strip().splitlines()) == 1


def test_a_jam_is_a_human_stopped_short_of_its_goal_for_the_last_ten_seconds():
    from types import SimpleNamespace

    jammed = runpy.run_path(str(JAMS))["jammed"]
    window, steps = 40, 70
    humans = np.zeros((steps, 2, 5))
    humans[:, :, 2] = 1.0  # both walk at 1 m/s ...
    goals = np.array([[5.0, 0.0], [0.0, 0.0]])  # ... the second has arrived (at the origin)
    assert jammed(SimpleNamespace(humans=humans, human_goals=goals), window) is False
    humans[-window:, 0, 2] = 0.0  # the first stops 5 m short for the last 10 s
    assert jammed(SimpleNamespace(humans=humans, human_goals=goals), window) is True
    humans[-window:, 1, 2], humans[-window:, 0, 2] = 0.0, 1.0  # stopped at its goal is no jam
    assert jammed(SimpleNamespace(humans=humans, human_goals=goals), window) is False
    assert jammed(SimpleNamespace(humans=humans[:50], human_goals=goals), window) is None  # under 15 s


SARL_ACTING = BENCH.parent / "bench_sarl_acting.py"


def test_bench_sarl_acting_times_both_forwards_and_restores_the_acting_one(capsys, monkeypatch):
    from crowdplan.policies.attention_value import AttentionValue

    acting = AttentionValue.__call__
    monkeypatch.setattr(sys, "argv", [str(SARL_ACTING), "--repeats", "1", "--calls", "1"])
    runpy.run_path(str(SARL_ACTING), run_name="__main__")
    out = capsys.readouterr().out
    rows = [r for r in table_rows(out) if not any("ms" in cell for cell in r)]
    assert [r[0] for r in rows] == ["| 162 x 5 (0)", "| 162 x 8 (3)", "| 1620 x 12 (0)", "| 1620 x 20 (4)"]
    for r in rows:
        assert float(r[1]) > 0 and float(r[3]) > 0 and float(r[6].rstrip(" |")) < 1e-5
    assert re.search(r"training forward: [0-9.]+ ms; acting forward: [0-9.]+ ms", out)
    assert AttentionValue.__call__ is acting


FREED = BENCH.parent / "bench_freed_memory.py"


@pytest.mark.slow
def test_bench_freed_memory_times_both_settings_for_both_networks(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", [str(FREED), "--repeats", "1", "--steps", "2"])
    runpy.run_path(str(FREED), run_name="__main__")
    rows = table_rows(capsys.readouterr().out)[1:]
    assert [(r[0], r[1]) for r in rows] == [
        ("| sarl", "glibc defaults"),
        ("| sarl", "kept"),
        ("| dvl", "glibc defaults"),
        ("| dvl", "kept"),
    ]
    assert rows[1][3] == "0-0"  # kept memory: no page faults in the learning steps
    for r in rows:
        best, worst = (float(x) for x in r[2].split(" / "))
        assert 0 < best <= worst
