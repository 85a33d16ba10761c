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
