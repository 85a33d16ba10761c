"""Stable-Baselines3 runs on the env unchanged: its checker passes and the example script trains PPO."""

import importlib.util
import warnings
from pathlib import Path

import pytest

sb3 = pytest.importorskip("stable_baselines3")

from crowdplan.envs.crowd_env import CrowdNavEnv  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "train_ppo_sb3.py"


@pytest.mark.parametrize("observation", ["flat", "structured", "robot_centric"])
def test_sb3_env_checker_passes(observation):
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # (N, 5) humans are meant as a set; SB3's MultiInputPolicy flattens them, after this advice.
        warnings.filterwarnings("ignore", message=".*humans has an unconventional shape")
        check_env(CrowdNavEnv(observation=observation), warn=True)


def test_example_trains_ppo_on_a_tiny_budget(capsys):
    spec = importlib.util.spec_from_file_location("train_ppo_sb3", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    result = example.main(["--timesteps", "256", "--eval-episodes", "2", "--set", "sim.n_humans=2"])
    assert result["model"].num_timesteps >= 256
    rates = [result[k] for k in ("success_rate", "collision_rate", "timeout_rate")]
    assert sum(rates) == pytest.approx(1.0)
    assert "2 test cases" in capsys.readouterr().out


def test_example_trains_the_same_on_the_adapter_as_on_dummy_vec_env():
    """--vec crowdplan (the default) only changes speed: the same seed gives the same model."""
    spec = importlib.util.spec_from_file_location("train_ppo_sb3", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    common = ["--timesteps", "128", "--n-envs", "2", "--eval-episodes", "2", "--set", "sim.n_humans=2"]
    models = [example.main(common + ["--vec", vec])["model"] for vec in ("crowdplan", "dummy")]
    ours, theirs = (m.policy.state_dict() for m in models)
    for key, value in ours.items():
        assert (value == theirs[key]).all(), key


def test_example_writes_the_learning_curve_with_shaping(tmp_path):
    spec = importlib.util.spec_from_file_location("train_ppo_sb3", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    argv = [
        "--timesteps",
        "256",
        "--n-envs",
        "2",
        "--eval-episodes",
        "2",
        "--set",
        "sim.n_humans=2",
        "--set",
        "reward.shaping=progress",
        "--log-dir",
        str(tmp_path),
        "--eval-every",
        "128",
        "--curve-episodes",
        "2",
    ]
    example.main(argv)
    import json

    curve = [json.loads(line) for line in (tmp_path / "curve.jsonl").read_text().splitlines()]
    assert [row["timesteps"] for row in curve][:1] == [128] and curve[0]["success_rate"] >= 0.0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["episodes"] == 2 and "reward.shaping=progress" in summary["overrides"]
    assert [p.name for p in (tmp_path / "monitor").iterdir()] == ["vec.monitor.csv"]  # --vec crowdplan: one file
    assert (tmp_path / "latest.zip").is_file()


def test_example_continues_a_saved_model_with_its_step_count_and_a_robot_centric_observation(tmp_path):
    """--init: a run cut short goes on from its zip; --timesteps is the total, and the curve keeps counting."""
    spec = importlib.util.spec_from_file_location("train_ppo_sb3", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    common = ["--n-envs", "2", "--eval-episodes", "1", "--set", "sim.n_humans=2", "--observation", "robot_centric"]
    common += ["--n-steps", "64", "--batch-size", "64", "--n-epochs", "1", "--ent-coef", "0.01"]
    first = example.main(common + ["--timesteps", "128", "--out", str(tmp_path / "a.zip")])["model"]
    assert first.num_timesteps == 128 and first.ent_coef == 0.01
    log = tmp_path / "log"
    argv = ["--timesteps", "384", "--init", str(tmp_path / "a.zip"), "--log-dir", str(log), "--eval-every", "128"]
    second = example.main(common + argv + ["--curve-episodes", "1"])["model"]
    assert second.num_timesteps == 384
    import json

    rows = [json.loads(line)["timesteps"] for line in (log / "curve.jsonl").read_text().splitlines()]
    assert rows == [256, 384]  # the next points after the 128 steps it started from
    assert (log / "progress.csv").read_text().startswith("time/")  # SB3's own losses per rollout
    with pytest.raises(SystemExit, match="no such model zip"):
        example.main(common + ["--init", str(tmp_path / "missing.zip")])
