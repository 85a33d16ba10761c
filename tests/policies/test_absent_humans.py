"""Rows of no one (radius < 0: absent from a replayed scene) change no policy's decision."""

import dataclasses

import numpy as np
import pytest

from crowdplan import types as T
from crowdplan.config import load_config
from crowdplan.policies.base import DUMMY_DISTANCE_M, DUMMY_RADIUS_M, Observation, present_first
from crowdplan.policies.registry import make_policy
from crowdplan.scenarios import case_rng, sample_episode
from crowdplan.sim import CrowdWorld

CFG = load_config(None, ["sim.n_humans=6"])


def _observations() -> Observation:
    """Three states of 6 ORCA humans, a few steps into three test cases."""
    world = CrowdWorld(CFG.sim, CFG.orca, 3)
    for b in range(3):
        world.reset(b, sample_episode(case_rng("test", b), CFG.sim, "test"))
    for _ in range(6):
        world.step(np.tile([0.0, 0.6], (3, 1)))
    s = world.state
    return Observation(s.robot_full(), s.humans_observable(), CFG.sim.time_step_s)


def _with_absent(obs: Observation) -> Observation:
    """The same states with three absent rows between the humans, one on top of each robot."""
    absent = np.zeros((obs.batch_size, 3, T.HUMAN_DIM))
    absent[..., T.H_PX : T.H_PY + 1] = obs.robot[:, None, T.R_PX : T.R_PY + 1]
    absent[..., T.H_VX] = 1.0
    absent[..., T.H_RADIUS] = T.ABSENT_RADIUS
    h = obs.humans
    humans = np.concatenate([h[:, :1], absent[:, :1], h[:, 1:4], absent[:, 1:], h[:, 4:]], axis=1)
    return dataclasses.replace(obs, humans=humans)


@pytest.mark.parametrize(
    ("name", "shield"),
    [
        ("orca", False),
        ("dvl", False),
        ("sarl", False),
        ("a2cmp", False),
        ("a2cmp_attention", False),
        ("a2cmp_robust", False),
        ("a2cmp_robust", True),
    ],
)
def test_absent_rows_change_no_decision(name, shield):
    policy = make_policy(name, CFG, crowd="nearest", shield=shield)
    obs = _observations()
    seen = policy.act(obs, np.random.default_rng(0))
    with_absent = policy.act(_with_absent(obs), np.random.default_rng(0))
    np.testing.assert_array_equal(with_absent.action_index, seen.action_index)
    np.testing.assert_allclose(with_absent.velocities, seen.velocities, atol=1e-9)


def test_a_fixed_input_network_reads_dummies_in_its_empty_slots():
    obs = _observations()
    few = dataclasses.replace(obs, humans=obs.humans.copy())
    few.humans[:, 3:, T.H_RADIUS] = T.ABSENT_RADIUS  # three of the six have left
    out = present_first(few, width=5, dummies=True)
    assert out.humans.shape == (3, 5, T.HUMAN_DIM)
    present = np.sort(np.hypot(*(obs.humans[:, :3, :2] - obs.robot[:, None, :2]).transpose(2, 0, 1)), axis=1)
    got = np.hypot(*(out.humans[..., :2] - obs.robot[:, None, :2]).transpose(2, 0, 1))
    np.testing.assert_allclose(got[:, :3], present)  # the present humans, nearest first
    assert (got[:, 3:] >= DUMMY_DISTANCE_M - 1e-9).all() and (out.humans[:, 3:, T.H_RADIUS] == DUMMY_RADIUS_M).all()
    assert (out.humans[:, 3:, T.H_VX : T.H_VY + 1] == 0).all()  # standing
    to_goal = obs.robot[:, T.R_GX : T.R_GY + 1] - obs.robot[:, T.R_PX : T.R_PY + 1]
    behind = out.humans[:, 3:, :2] - obs.robot[:, None, :2]
    assert (np.einsum("bkd,bd->bk", behind, to_goal) < 0).all()  # behind the robot, away from its goal
    padded = present_first(few, width=5, dummies=False)  # a crowd-pooling network: rows of no one instead
    assert (padded.humans[:, 3:, T.H_RADIUS] == T.ABSENT_RADIUS).all()
    for name in ("dvl", "a2cmp"):  # they act on such a state, reading the dummies
        policy = make_policy(name, CFG, crowd="nearest")
        assert np.isfinite(policy.act(few, np.random.default_rng(0)).velocities).all()
