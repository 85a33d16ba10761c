"""The single Gymnasium env: API conformance, determinism, episode ends, info, actions and rendering."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import crowdplan.envs
from crowdplan.config import Config, SimConfig
from crowdplan.envs.crowd_env import CrowdNavEnv
from crowdplan.envs.rewards import TERMS
from crowdplan.errors import CrowdplanError
from crowdplan.scenarios import case_rng, sample_episode
from crowdplan.sim.world import ActionError
from crowdplan.types import Outcome

FULL_SPEED_EAST = 5  # 1 + heading 0 * 5 speeds + speed index 4: (v_pref, 0)
CONSTANT_HUMANS = ["sim.human_policy=constant_velocity"]


def run_episode(env, seed, actions, options=None):
    """Observations, rewards and infos of one episode under a fixed action sequence (cycled)."""
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards, infos = [obs], [], [info]
    for t in range(10_000):
        obs, reward, terminated, truncated, info = env.step(actions[t % len(actions)])
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            return np.asarray(observations), np.asarray(rewards), infos, terminated, truncated
    raise AssertionError("episode never ended")


@pytest.mark.parametrize("observation", ["flat", "structured", "robot_centric"])
@pytest.mark.parametrize("env_id", sorted(crowdplan.envs.ENV_IDS))
def test_check_env_passes_for_every_registered_id(env_id, observation):
    env = gym.make(env_id, observation=observation)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning is a failure
        check_env(env.unwrapped)
    assert env.unwrapped.cfg.sim.scenario == crowdplan.envs.ENV_IDS[env_id]


def test_spaces_are_the_papers():
    env = gym.make("crowdplan/CircleCrossing-v0")
    assert env.observation_space.shape == (34,) and env.observation_space.dtype == np.float32
    assert env.action_space == gym.spaces.Discrete(81)
    assert gym.make("crowdplan/CircleCrossing-v0", overrides=["sim.n_humans=10"]).observation_space.shape == (59,)
    assert CrowdNavEnv(Config(sim=SimConfig(n_humans=3))).observation_space.shape == (24,)


def test_structured_observation_holds_the_flat_numbers():
    flat, structured = CrowdNavEnv(), CrowdNavEnv(observation="structured")
    a, _ = flat.reset(seed=5)
    b, _ = structured.reset(seed=5)
    assert structured.observation_space.contains(b)
    np.testing.assert_array_equal(b["robot"], a[:9])
    np.testing.assert_array_equal(b["humans"].reshape(-1), a[9:])
    np.testing.assert_array_equal(b["mask"], np.ones(5, dtype=np.float32))


def test_same_seed_gives_the_identical_episode():
    actions = np.random.default_rng(0).integers(0, 81, size=200).tolist()
    obs1, rew1, _, _, _ = run_episode(CrowdNavEnv(), 3, actions)
    obs2, rew2, _, _, _ = run_episode(CrowdNavEnv(), 3, actions)
    np.testing.assert_array_equal(obs1, obs2)
    np.testing.assert_array_equal(rew1, rew2)
    other, _, _, _, _ = run_episode(CrowdNavEnv(), 4, actions)
    assert other.shape != obs1.shape or not np.array_equal(other, obs1)


def test_reset_draws_only_from_the_env_generator():
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    env = CrowdNavEnv()
    first, _ = env.reset(seed=9)
    second, _ = env.reset()
    env.step(FULL_SPEED_EAST)
    assert np.array_equal(np.random.get_state()[1], before)  # the global numpy stream is untouched
    replay = CrowdNavEnv()
    np.testing.assert_array_equal(replay.reset(seed=9)[0], first)
    np.testing.assert_array_equal(replay.reset()[0], second)
    assert not np.array_equal(first, second)


def test_case_option_runs_the_indexed_case():
    env = CrowdNavEnv(phase="test")
    obs, _ = env.reset(seed=0, options={"case": 17})
    spec = sample_episode(case_rng("test", 17), env.cfg.sim, "test")
    np.testing.assert_array_equal(obs[:2], [-4.0, 0.0])
    np.testing.assert_array_equal(obs[5:7], [4.0, 0.0])
    np.testing.assert_allclose(obs[9:].reshape(5, 5)[:, :2], spec.human_pos, atol=1e-6)
    assert env.case == 17
    np.testing.assert_array_equal(env.reset(seed=99, options={"case": 17})[0], obs)  # the seed plays no part


def test_stopped_robot_times_out_at_exactly_100_steps():
    env = CrowdNavEnv(phase="test", overrides=CONSTANT_HUMANS)
    for case in range(20):
        _, rewards, infos, terminated, truncated = run_episode(env, 0, [0], options={"case": case})
        if infos[-1]["outcome"] != Outcome.COLLISION:
            break
    else:
        raise AssertionError("every case collided with a stopped robot")
    assert len(rewards) == 100 and truncated and not terminated
    assert infos[-1]["outcome"] is Outcome.TIMEOUT and infos[-1]["time_s"] == 25.0
    assert all(i["outcome"] is Outcome.RUNNING for i in infos[:-1])
    with pytest.raises(CrowdplanError, match="call reset"):
        env.step(0)


def test_reaching_the_goal_terminates_with_the_success_reward():
    env = CrowdNavEnv(phase="test", overrides=["sim.n_humans=0"])
    obs, rewards, infos, terminated, truncated = run_episode(env, 0, [FULL_SPEED_EAST])
    assert terminated and not truncated and infos[-1]["outcome"] is Outcome.SUCCESS
    assert len(rewards) == 31  # 8 m to go, done within 0.3 m of the goal, at 1 m/s and 0.25 s steps
    assert rewards[-1] == 1.0 and infos[-1]["reward_terms"]["success"] == 1.0 and np.all(rewards[:-1] == 0.0)
    np.testing.assert_allclose(obs[-1][:2], [3.75, 0.0], atol=1e-5)


def test_collision_terminates_with_the_collision_reward():
    env = CrowdNavEnv(phase="test", overrides=CONSTANT_HUMANS)
    for case in range(50):
        _, rewards, infos, terminated, _ = run_episode(env, 0, [FULL_SPEED_EAST], options={"case": case})
        if infos[-1]["outcome"] is Outcome.COLLISION:
            break
    else:
        raise AssertionError("no collision in 50 cases of driving straight through constant-velocity humans")
    assert terminated and rewards[-1] == -0.25 and infos[-1]["min_separation_m"] < 0.0
    assert infos[-1]["reward_terms"]["collision"] == -0.25


def test_info_holds_outcome_terms_separation_and_time():
    env = CrowdNavEnv()
    _, info = env.reset(seed=1)
    assert info["outcome"] is Outcome.RUNNING and info["time_s"] == 0.0
    for t in range(1, 6):
        _, reward, _, _, info = env.step(FULL_SPEED_EAST)
        assert set(info) == {"outcome", "reward_terms", "min_separation_m", "time_s"}
        assert isinstance(info["outcome"], Outcome)
        assert set(info["reward_terms"]) == set(TERMS)
        assert all(type(v) is float for v in info["reward_terms"].values())
        assert reward == pytest.approx(sum(info["reward_terms"].values()))
        assert type(info["min_separation_m"]) is float and np.isfinite(info["min_separation_m"])
        assert info["time_s"] == pytest.approx(0.25 * t)


@pytest.mark.parametrize("action", [81, -1, 2.5, 3.0, float("nan"), "3", True, None, [1, 2]])
def test_bad_actions_are_rejected_with_a_one_line_message(action):
    env = CrowdNavEnv()
    env.reset(seed=0)
    with pytest.raises(ActionError) as err:
        env.step(action)
    message = str(err.value)
    assert "\n" not in message and "action" in message
    assert isinstance(err.value, CrowdplanError)


def test_integer_like_actions_are_accepted():
    env = CrowdNavEnv()
    env.reset(seed=0)
    for action in (np.int64(3), np.int32(80), np.array(4), np.array([5], dtype=np.int8), 0):
        env.step(action)


def test_bad_arguments_are_rejected():
    with pytest.raises(CrowdplanError, match="phase"):
        CrowdNavEnv(phase="training")
    with pytest.raises(CrowdplanError, match="observation"):
        CrowdNavEnv(observation="image")
    with pytest.raises(CrowdplanError, match="render_mode"):
        CrowdNavEnv(render_mode="ansi")
    with pytest.raises(CrowdplanError, match="did you mean"):
        CrowdNavEnv(overrides=["sim.n_human=3"])
    env = CrowdNavEnv()
    with pytest.raises(CrowdplanError, match="reset"):
        env.step(0)
    with pytest.raises(CrowdplanError, match="option"):
        env.reset(options={"cases": 1})
    with pytest.raises(CrowdplanError, match="case"):
        env.reset(options={"case": -1})


def test_rgb_array_render_draws_the_scene():
    env = gym.make("crowdplan/SquareCrossing-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8 and frame.shape[0] > 100
    yellow = (frame[..., 0] > 200) & (frame[..., 1] > 170) & (frame[..., 2] < 80)
    assert yellow.sum() > 50  # the robot
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10  # humans, goal, outline, text
    env.step(FULL_SPEED_EAST)
    assert not np.array_equal(env.render(), frame)
    env.close()


def test_human_render_mode_runs_headless():
    env = CrowdNavEnv(render_mode="human", overrides=["sim.n_humans=12", "sim.time_step_s=0.05"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Agg cannot show a window and says so
        env.reset(seed=0)
        assert env.step(0)[0].shape == (69,) and env.render() is None
    env.close()


def test_unicycle_actions_turn_from_the_heading_and_never_break_the_limit():
    env = CrowdNavEnv(phase="test", overrides=["sim.n_humans=0", "sim.kinematics=unicycle"])
    env.reset(options={"case": 0})
    assert env.state.robot_theta[0] == 0.0  # facing the goal at (4, 0)
    left_full = 1 + 15 * 5 + 4  # largest left turn, full speed
    for k in range(1, 5):
        env.step(left_full)
        np.testing.assert_allclose(env.state.robot_theta[0], k * np.pi / 4)
    rng = np.random.default_rng(0)
    env.reset(options={"case": 1})
    for _ in range(40):  # random actions: the world would raise on any infeasible turn
        _, _, term, trunc, _ = env.step(int(rng.integers(env.action_space.n)))
        if term or trunc:
            break
