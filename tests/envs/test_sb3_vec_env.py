"""The SB3 VecEnv adapter: the same episodes as DummyVecEnv, SB3's autoreset contract, and PPO trains on it."""

import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor  # noqa: E402

from crowdplan.envs.crowd_env import CrowdNavEnv  # noqa: E402
from crowdplan.envs.sb3_vec_env import CrowdNavSB3VecEnv  # noqa: E402
from crowdplan.errors import CrowdplanError  # noqa: E402
from crowdplan.types import Outcome  # noqa: E402

TWO = ["sim.n_humans=2"]


def _dummy(n, **kwargs):
    return DummyVecEnv([lambda: CrowdNavEnv(**kwargs) for _ in range(n)])


def _same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
    else:
        np.testing.assert_array_equal(a, b)
        assert a.dtype == b.dtype


@pytest.mark.parametrize("observation", ["flat", "structured"])
def test_same_episodes_as_dummy_vec_env(observation):
    kwargs = {"overrides": TWO, "observation": observation}
    ours, theirs = CrowdNavSB3VecEnv(3, **kwargs), _dummy(3, **kwargs)
    ours.seed(5)
    theirs.seed(5)
    _same(ours.reset(), theirs.reset())
    rng, finished = np.random.default_rng(0), 0
    for _ in range(150):
        actions = rng.integers(0, 81, 3)
        (o1, r1, d1, i1), (o2, r2, d2, i2) = ours.step(actions), theirs.step(actions)
        _same(o1, o2)
        _same(r1, r2)
        _same(d1, d2)
        for a, b in zip(i1, i2, strict=True):
            assert a["outcome"] == b["outcome"] and a["reward_terms"] == b["reward_terms"]
            assert ("terminal_observation" in a) == ("terminal_observation" in b)
            if "terminal_observation" in b:
                finished += 1
                assert a["TimeLimit.truncated"] == b["TimeLimit.truncated"]
                _same(a["terminal_observation"], b["terminal_observation"])
    assert finished >= 3  # the comparison covered autoresets


def test_autoreset_contract_and_spaces():
    env = CrowdNavSB3VecEnv(4, overrides=TWO + ["sim.time_limit_s=1.0"])  # 4 steps: timeouts come fast
    env.seed(0)
    obs = env.reset()
    assert obs.shape == (4, 19) and obs.dtype == np.float32 and len(env.reset_infos) == 4
    stop = np.zeros(4, dtype=np.int64)  # standing still: every episode times out at step 4
    for step in range(1, 5):
        obs, rewards, dones, infos = env.step(stop)
        assert obs.shape == (4, 19) and rewards.shape == (4,) and rewards.dtype == np.float32
        assert all(env.observation_space.contains(o) for o in obs)
        assert dones.all() == (step == 4)
    for info in infos:
        assert info["TimeLimit.truncated"] and not info["is_success"] and info["outcome"] == Outcome.TIMEOUT
        assert env.observation_space.contains(info["terminal_observation"])
    assert not np.array_equal(obs, np.stack([i["terminal_observation"] for i in infos]))  # rows are new episodes
    assert env.get_attr("cfg")[0] is env.cfg and env.env_is_wrapped(VecMonitor) == [False] * 4


def test_indexed_cases_through_set_options():
    env = CrowdNavSB3VecEnv(2, overrides=TWO, phase="test")
    env.set_options({"case": 3})
    single = CrowdNavEnv(overrides=TWO, phase="test")
    expected, _ = single.reset(options={"case": 3})
    obs = env.reset()
    np.testing.assert_array_equal(obs[0], expected)
    np.testing.assert_array_equal(obs[1], expected)
    env.set_options({"cases": 1})
    with pytest.raises(CrowdplanError, match="only option is 'case'"):
        env.reset()


def test_bad_use_is_one_line_error():
    with pytest.raises(CrowdplanError, match="drop autoreset_mode"):
        CrowdNavSB3VecEnv(2, autoreset_mode="next-step")
    env = CrowdNavSB3VecEnv(2, overrides=TWO)
    with pytest.raises(CrowdplanError, match="share one batched world"):
        env.set_attr("phase", "test")


def test_ppo_learns_on_the_adapter_with_episode_stats():
    env = VecMonitor(CrowdNavSB3VecEnv(8, overrides=TWO + ["sim.time_limit_s=3.0"]))
    model = sb3.PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(512)
    assert model.num_timesteps >= 512
    assert len(model.ep_info_buffer) > 0 and len(model.ep_success_buffer) > 0  # infos reached SB3's buffers
