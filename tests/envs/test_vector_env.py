"""The vector env: Gymnasium 1.x autoreset semantics, info masks, seeding, and agreement with the single env."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import crowdplan.envs  # noqa: F401
from crowdplan.envs.crowd_env import CrowdNavEnv
from crowdplan.envs.vector_env import CrowdNavVectorEnv
from crowdplan.errors import CrowdplanError
from crowdplan.sim.world import ActionError
from crowdplan.types import Outcome

FULL_SPEED_EAST = 5
# No humans, a 1 m circle, a 3 s limit: east at full speed reaches the goal on step 7, stopping times out on step 12.
SMALL = ["sim.n_humans=0", "sim.circle_radius_m=1.0", "sim.time_limit_s=3.0"]
ACTIONS = np.array([FULL_SPEED_EAST, 0])


def test_make_vec_builds_one_batched_world():
    envs = gym.make_vec("crowdplan/CircleCrossing-v0", num_envs=4, vectorization_mode="vector_entry_point")
    core = envs.unwrapped
    assert isinstance(core, CrowdNavVectorEnv) and core._world.batch_size == 4
    assert core.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert envs.observation_space.shape == (4, 34) and envs.single_action_space == gym.spaces.Discrete(81)
    obs, info = envs.reset(seed=0)
    assert envs.observation_space.contains(obs) and info["_outcome"].all()


def test_next_step_autoreset():
    envs = CrowdNavVectorEnv(2, phase="test", overrides=SMALL)
    obs, _ = envs.reset(seed=0)
    start = obs.copy()
    for _ in range(7):
        obs, reward, terminated, truncated, info = envs.step(ACTIONS)
    assert terminated.tolist() == [True, False] and reward[0] == 1.0 and info["outcome"][0] == Outcome.SUCCESS
    # The next step resets sub-env 0, ignoring its action; sub-env 1 steps on.
    obs, reward, terminated, truncated, info = envs.step(ACTIONS)
    np.testing.assert_array_equal(obs[0], start[0])
    assert reward[0] == 0.0 and not terminated[0] and not truncated[0]
    assert info["outcome"].tolist() == [Outcome.RUNNING, Outcome.RUNNING] and info["time_s"].tolist() == [0.0, 2.0]
    assert info["_outcome"].all() and info["reward_terms"]["_success"].all()
    for _ in range(4):
        obs, reward, terminated, truncated, info = envs.step(ACTIONS)
    assert truncated.tolist() == [False, True] and info["outcome"][1] == Outcome.TIMEOUT
    obs, *_ = envs.step(ACTIONS)
    np.testing.assert_array_equal(obs[1], start[1])


def test_same_step_autoreset_reports_the_final_step():
    envs = CrowdNavVectorEnv(2, phase="test", overrides=SMALL, autoreset_mode="SameStep")
    start, _ = envs.reset(seed=0)
    for _ in range(7):
        obs, reward, terminated, _, info = envs.step(ACTIONS)
    assert terminated.tolist() == [True, False] and reward[0] == 1.0
    np.testing.assert_array_equal(obs[0], start[0])  # already the next episode
    assert info["_final_obs"].tolist() == [True, False] and info["final_obs"][0][0] == pytest.approx(0.75)
    final = info["final_info"]
    assert final["outcome"][0] == Outcome.SUCCESS and final["_outcome"].tolist() == [True, False]
    assert info["outcome"][0] == Outcome.RUNNING and info["time_s"][0] == 0.0


def test_disabled_autoreset_needs_a_masked_reset():
    envs = CrowdNavVectorEnv(2, phase="test", overrides=SMALL, autoreset_mode=AutoresetMode.DISABLED)
    start, _ = envs.reset(seed=0)
    for _ in range(7):
        envs.step(ACTIONS)
    with pytest.raises(CrowdplanError, match="reset_mask"):
        envs.step(ACTIONS)
    obs, info = envs.reset(options={"reset_mask": np.array([True, False])})
    assert info["_outcome"].tolist() == [True, False]
    np.testing.assert_array_equal(obs[0], start[0])
    assert obs[1][0] == pytest.approx(-1.0) and obs[1][2] == 0.0  # sub-env 1 kept its state (stopped at the start)
    envs.step(ACTIONS)


def test_subenv_matches_a_single_env_with_the_same_seed():
    b, seed, steps = 3, 10, 150
    envs = CrowdNavVectorEnv(b, overrides=["sim.time_limit_s=10.0"])  # 40-step episodes: several autoresets each
    actions = np.random.default_rng(1).integers(0, 81, size=(steps, b))
    vec_obs, _ = envs.reset(seed=seed)
    history = [(vec_obs, None, None, None)]
    for t in range(steps):
        obs, reward, terminated, truncated, _ = envs.step(actions[t])
        history.append((obs, reward, terminated, truncated))
    for i in range(b):
        single = CrowdNavEnv(overrides=["sim.time_limit_s=10.0"])
        obs, _ = single.reset(seed=seed + i)
        np.testing.assert_array_equal(history[0][0][i], obs)
        pending, episodes = False, 1
        for t in range(steps):
            if pending:
                obs, _ = single.reset()
                reward, terminated, truncated, pending, episodes = 0.0, False, False, False, episodes + 1
            else:
                obs, reward, terminated, truncated, _ = single.step(int(actions[t, i]))
                pending = terminated or truncated
            v_obs, v_reward, v_term, v_trunc = history[t + 1]
            np.testing.assert_array_equal(v_obs[i], obs, err_msg=f"sub-env {i}, step {t}")
            assert (v_reward[i], v_term[i], v_trunc[i]) == (reward, terminated, truncated)
        assert episodes >= 3


def test_seeding_is_reproducible():
    def rollout(seed):
        envs = CrowdNavVectorEnv(4, observation="structured")
        obs, _ = envs.reset(seed=seed)
        out, rewards = [obs["humans"]], []
        for a in np.random.default_rng(2).integers(0, 81, size=(110, 4)):
            obs, reward, *_ = envs.step(a)
            out.append(obs["humans"])
            rewards.append(reward)
        return np.stack(out), np.stack(rewards)

    a, b, c = rollout(7), rollout(7), rollout(8)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])
    per_env_seeds = CrowdNavVectorEnv(4, observation="structured").reset(seed=[7, 8, 9, 10])[0]["humans"]
    np.testing.assert_array_equal(per_env_seeds, a[0][0])


def test_reset_mask_and_cases():
    envs = CrowdNavVectorEnv(3, phase="test")
    obs, _ = envs.reset(seed=0, options={"cases": [3, None, 5]})
    single = CrowdNavEnv(phase="test")
    np.testing.assert_array_equal(obs[0], single.reset(options={"case": 3})[0])
    np.testing.assert_array_equal(obs[2], single.reset(options={"case": 5})[0])
    moved, *_ = envs.step(np.full(3, FULL_SPEED_EAST))
    obs, info = envs.reset(options={"reset_mask": np.array([False, True, False]), "cases": [None, 3, None]})
    np.testing.assert_array_equal(obs[[0, 2]], moved[[0, 2]])
    np.testing.assert_array_equal(obs[1], single.reset(options={"case": 3})[0])
    assert info["_time_s"].tolist() == [False, True, False] and envs.cases == [3, 3, 5]


def test_bad_input_is_rejected():
    envs = CrowdNavVectorEnv(2)
    with pytest.raises(CrowdplanError, match="reset"):
        envs.step(np.zeros(2, dtype=np.int64))
    envs.reset(seed=0)
    for bad in (np.array([0, 81]), np.array([0.0, 1.0]), np.array([1, 2, 3]), 4):
        with pytest.raises(ActionError):
            envs.step(bad)
    with pytest.raises(CrowdplanError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.array([False, False])})
    with pytest.raises(CrowdplanError, match="seeds"):
        envs.reset(seed=[1, 2, 3])


def test_render_gives_one_frame_per_subenv():
    envs = CrowdNavVectorEnv(2, render_mode="rgb_array")
    envs.reset(seed=0)
    frames = envs.render()
    assert len(frames) == 2 and frames[0].dtype == np.uint8 and frames[0].shape[2] == 3
    assert not np.array_equal(frames[0], frames[1])
    envs.close()
