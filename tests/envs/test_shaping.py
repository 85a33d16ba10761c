"""Potential-based progress shaping (``reward.shaping = "progress"``): telescoping, defaults, every consumer."""

import dataclasses

import numpy as np
import pytest

from crowdplan import types as T
from crowdplan.config import RewardConfig, load_config
from crowdplan.envs.actions import ActionSet
from crowdplan.envs.crowd_env import CrowdNavEnv
from crowdplan.envs.rewards import reward_terms, step_discount
from crowdplan.envs.vector_env import CrowdNavVectorEnv
from crowdplan.policies.base import Observation
from crowdplan.policies.dvl import DVLPolicy
from crowdplan.policies.features import value_input_dim
from crowdplan.policies.mlp import MLP
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.rollout import cases_for, run_episodes
from crowdplan.types import Outcome

FULL_SPEED_EAST = 5  # heading 0 at v_pref
SHAPED = ["reward.shaping=progress", "reward.shaping_coef=0.3"]


def _records(overrides, n=12, phase="train"):
    cfg = load_config(overrides=overrides)
    return cfg, run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for(phase, n), np.random.default_rng(0), batch_size=4)


def test_discounted_shaping_telescopes_over_each_episode():
    """sum_t gamma^t F_t = gamma^T Phi(s_T) - Phi(s_0), Phi = -coef * goal distance, Phi(s_T) = 0 after an end."""
    cfg, recs = _records(SHAPED + ["sim.time_limit_s=4", "sim.train_positions=disc"], n=16)  # both ends occur
    assert {r.outcome for r in recs} >= {Outcome.SUCCESS, Outcome.TIMEOUT}
    coef = cfg.reward.shaping_coef
    for rec in recs:
        g = float(step_discount(cfg.reward, rec.time_step_s, rec.robot[0, T.R_VPREF]))
        dist = np.hypot(*(rec.robot[:, [T.R_GX, T.R_GY]] - rec.robot[:, [T.R_PX, T.R_PY]]).T)
        phi_end = 0.0 if rec.outcome != Outcome.TIMEOUT else -coef * dist[-1]
        f = rec.reward_terms["shaping"]
        lhs = float(np.sum(g ** np.arange(rec.steps) * f))
        assert lhs == pytest.approx(g**rec.steps * phi_end + coef * dist[0], abs=1e-9)
        assert np.abs(f).max() > 0.0


def test_default_reward_is_the_paper_reward_and_shaping_only_adds_its_term():
    cfg, plain = _records([], n=8, phase="test")
    assert cfg.reward.shaping == "none"
    _, shaped = _records(SHAPED, n=8, phase="test")
    for a, b in zip(plain, shaped, strict=True):
        assert not a.reward_terms["shaping"].any()
        paper = sum(a.reward_terms[k] for k in ("collision", "success", "discomfort", "timeout"))
        np.testing.assert_array_equal(a.rewards, paper)
        np.testing.assert_array_equal(a.robot, b.robot)  # same (deterministic) trajectory
        np.testing.assert_allclose(b.rewards - b.reward_terms["shaping"], a.rewards, atol=1e-12)


def test_env_steps_carry_the_shaping_of_their_own_transition():
    cfg = load_config(overrides=SHAPED)
    env = CrowdNavEnv(config=cfg, phase="test")
    obs, _ = env.reset(options={"case": 0})
    g, coef = float(step_discount(cfg.reward, 0.25, 1.0)), cfg.reward.shaping_coef
    for _ in range(200):
        nxt, reward, terminated, truncated, info = env.step(FULL_SPEED_EAST)
        d, d_next = (np.hypot(o[5] - o[0], o[6] - o[1]) for o in (obs, nxt))
        phi_next = 0.0 if terminated else -coef * d_next
        assert info["reward_terms"]["shaping"] == pytest.approx(g * phi_next + coef * d, abs=1e-5)  # float32 obs
        assert reward == pytest.approx(sum(info["reward_terms"].values()))
        obs = nxt
        if terminated or truncated:
            break
    assert terminated


def test_dvl_lookahead_adds_the_shaping_of_each_candidate():
    cfg = load_config(overrides=["sim.n_humans=1"])
    net = MLP(value_input_dim(1), (8,), np.random.default_rng(1))
    robot = np.zeros((1, T.ROBOT_DIM))
    robot[0, [T.R_PX, T.R_PY, T.R_RADIUS, T.R_GX, T.R_GY, T.R_VPREF]] = [0.0, 0.0, 0.3, 4.0, 0.0, 1.0]
    obs = Observation(robot, np.array([[[0.0, 3.0, 0.0, 0.0, 0.3]]]), 0.25)
    shaped_cfg = dataclasses.replace(cfg.reward, shaping="progress", shaping_coef=0.5)
    acts = ActionSet(cfg.actions)
    q0 = DVLPolicy(net, acts, cfg.reward, cfg.sim).action_values(obs)
    q1 = DVLPolicy(net, acts, shaped_cfg, cfg.sim).action_values(obs)
    nxt = robot[0, [T.R_PX, T.R_PY]] + acts.to_velocity(np.arange(acts.n), 1.0) * 0.25
    g = float(step_discount(cfg.reward, 0.25, 1.0))
    expected = g * (-0.5 * np.linalg.norm(nxt - [4.0, 0.0], axis=1)) + 0.5 * 4.0
    np.testing.assert_allclose(q1[0] - q0[0], expected, atol=1e-9)


def test_shaping_options_are_checked():
    with pytest.raises(ValueError, match="reward.shaping"):
        RewardConfig(shaping="distance")
    with pytest.raises(ValueError, match="reward.shaping_coef"):
        RewardConfig(shaping_coef=float("nan"))
    with pytest.raises(ValueError, match="needs goal_dist_m"):
        reward_terms(
            RewardConfig(shaping="progress"),
            np.ones(1),
            np.zeros(1, bool),
            np.zeros(1, bool),
            np.zeros(1, bool),
            0.2,
            0.25,
        )


def test_vector_env_gives_the_single_env_shaping():
    cfg = load_config(overrides=SHAPED)
    single = CrowdNavEnv(config=cfg, phase="test")
    single.reset(options={"case": 0})
    envs = CrowdNavVectorEnv(2, config=cfg, phase="test")
    envs.reset(options={"cases": [0, 0]})
    for _ in range(5):
        _, r1, *_ = single.step(FULL_SPEED_EAST)
        _, r2, _, _, info = envs.step(np.array([FULL_SPEED_EAST, FULL_SPEED_EAST]))
        assert r2.tolist() == [r1, r1] and info["reward_terms"]["shaping"][0] != 0.0
