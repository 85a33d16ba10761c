"""``--policy sb3:model.zip``: an SB3 model scores the same through crowdplan as in its own env loop."""

import zipfile

import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")

from crowdplan.cli.main import main  # noqa: E402
from crowdplan.config import load_config  # noqa: E402
from crowdplan.envs.crowd_env import CrowdNavEnv  # noqa: E402
from crowdplan.envs.sb3_vec_env import CrowdNavSB3VecEnv  # noqa: E402
from crowdplan.errors import CrowdplanError  # noqa: E402
from crowdplan.policies.registry import make_policy  # noqa: E402
from crowdplan.rollout import cases_for, run_episodes  # noqa: E402

TWO = ["sim.n_humans=2"]


def _save(model, path):
    model.save(path)
    return str(path)


@pytest.fixture(scope="module")
def zips(tmp_path_factory):
    """A PPO trained a little (flat), an untrained A2C (structured), untrained PPOs (unicycle; robot-centric)."""
    d = tmp_path_factory.mktemp("sb3")
    ppo = sb3.PPO("MlpPolicy", CrowdNavSB3VecEnv(4, overrides=TWO), n_steps=32, batch_size=64, n_epochs=1, seed=0)
    ppo.learn(256)
    a2c = sb3.A2C("MultiInputPolicy", CrowdNavSB3VecEnv(2, overrides=TWO, observation="structured"), seed=1)
    uni = ["sim.n_humans=1", "sim.kinematics=unicycle"]
    unicycle = sb3.PPO("MlpPolicy", CrowdNavSB3VecEnv(2, overrides=uni), seed=2)
    centric = sb3.PPO("MlpPolicy", CrowdNavSB3VecEnv(2, overrides=TWO, observation="robot_centric"), seed=3)
    return {
        "robot_centric": (_save(centric, d / "centric.zip"), TWO, "robot_centric"),
        "flat": (_save(ppo, d / "ppo.zip"), TWO, "flat"),
        "structured": (_save(a2c, d / "a2c.zip"), TWO, "structured"),
        "unicycle": (_save(unicycle, d / "uni.zip"), uni, "flat"),
    }


def _gym_loop(model, overrides, observation, case):
    """The model in its own env, as examples/train_ppo_sb3.py scores it: (outcome, robot states)."""
    env = CrowdNavEnv(phase="test", overrides=overrides, observation=observation)
    obs, info = env.reset(options={"case": case})
    robots, done = [env.state.robot_full()[0]], False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(int(action))
        robots.append(env.state.robot_full()[0])
        done = terminated or truncated
    return info["outcome"], np.array(robots)


@pytest.mark.parametrize("which", ["flat", "structured", "unicycle", "robot_centric"])
def test_crowdplan_runs_the_model_as_its_env_does(zips, which):
    path, overrides, observation = zips[which]
    cfg = load_config(None, overrides)
    policy = make_policy(f"sb3:{path}", cfg)
    assert policy.name.startswith("sb3:") and policy.kind == observation
    records = run_episodes(cfg, policy, cases_for("test", 3), np.random.default_rng(0), batch_size=3)
    for rec in records:
        outcome, robots = _gym_loop(policy.model, overrides, observation, rec.case.index)
        assert rec.outcome == outcome
        np.testing.assert_allclose(rec.robot, robots, atol=1e-6)
        assert (rec.action_index >= 0).all()


def test_sampling_uses_only_the_rollout_generator(zips):
    import torch

    path, overrides, _ = zips["flat"]
    cfg = load_config(None, overrides)
    policy = make_policy(f"sb3:{path}", cfg, mode="sample")
    runs = []
    for torch_seed in (0, 1):
        torch.manual_seed(torch_seed)
        runs.append(run_episodes(cfg, policy, cases_for("test", 2), np.random.default_rng(7), batch_size=2))
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a.action_index, b.action_index)
    other = run_episodes(cfg, policy, cases_for("test", 2), np.random.default_rng(8), batch_size=2)
    assert any(not np.array_equal(a.action_index, b.action_index) for a, b in zip(runs[0], other, strict=True))


def test_cli_evaluates_an_sb3_zip(zips, capsys):
    path, _, _ = zips["flat"]
    assert main(["evaluate", "--policy", f"sb3:{path}", "--humans", "2", "--episodes", "2", "--json"]) == 0
    assert '"episodes": 2' in capsys.readouterr().out


def _error(spec, overrides=TWO) -> str:
    with pytest.raises(CrowdplanError) as e:
        make_policy(spec, load_config(None, overrides))
    assert "\n" not in str(e.value)
    return str(e.value)


def test_wrong_crowd_size_or_action_set_is_one_line(zips):
    path, _, _ = zips["flat"]
    assert "shape (19,) but this scene gives (24,) (3 humans)" in _error(f"sb3:{path}", ["sim.n_humans=3"])
    assert "Discrete(41)" in _error(f"sb3:{path}", TWO + ["actions.n_headings=8"])


def test_missing_or_corrupt_zips_are_one_line(tmp_path):
    assert "no SB3 model file" in _error(f"sb3:{tmp_path / 'none.zip'}")
    junk = tmp_path / "junk.zip"
    junk.write_bytes(b"not a zip at all")
    assert "is not an SB3 model zip (BadZipFile)" in _error(f"sb3:{junk}")
    empty = tmp_path / "empty.zip"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("other.txt", "x")
    assert "is not an SB3 model zip (KeyError)" in _error(f"sb3:{empty}")
    broken = tmp_path / "broken.zip"
    with zipfile.ZipFile(broken, "w") as z:
        z.writestr("data", "{}")
    assert "is not a loadable PPO model" in _error(f"sb3:{broken}")


def test_cli_reports_a_bad_zip_in_one_line(tmp_path, capsys):
    junk = tmp_path / "junk.zip"
    junk.write_bytes(b"\x00" * 10)
    assert main(["evaluate", "--policy", f"sb3:{junk}", "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crowdplan: error: ") and err.count("\n") == 1


def test_a_dqn_zip_loads_and_refuses_sampling(tmp_path):
    env = CrowdNavSB3VecEnv(1, overrides=TWO)
    path = _save(sb3.DQN("MlpPolicy", env, buffer_size=100, learning_starts=10, seed=0), tmp_path / "dqn.zip")
    cfg = load_config(None, TWO)
    policy = make_policy(f"sb3:{path}", cfg)
    assert type(policy.model).__name__ == "DQN"
    records = run_episodes(cfg, policy, cases_for("test", 1), np.random.default_rng(0))
    assert records[0].outcome == _gym_loop(policy.model, TWO, "flat", 0)[0]
    with pytest.raises(CrowdplanError, match="drop --sample"):
        make_policy(f"sb3:{path}", cfg, mode="sample")
