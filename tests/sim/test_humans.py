"""Human behaviours: ORCA humans avoid each other and a visible robot, ignore an invisible one."""

import dataclasses

import numpy as np
import pytest

from crowdplan.config import OrcaConfig, SimConfig
from crowdplan.scenarios import case_rng, sample_episode
from crowdplan.sim import CrowdWorld
from crowdplan.sim.geometry import closest_approach

# ORCA (radius margin 0.01 m, float32 RVO2) keeps humans apart up to float error; over the whole step
# (closest approach between step ends) we allow 1 mm of overlap.
HUMAN_OVERLAP_TOLERANCE_M = 1e-3


def human_gaps_over_step(pos0, pos1, radius, dt):
    """Smallest surface gap between any two humans over a step of linear motion, per slot."""
    vel = (pos1 - pos0) / dt
    i, j = np.triu_indices(pos0.shape[1], k=1)
    centre = closest_approach(pos0[:, i] - pos0[:, j], vel[:, i] - vel[:, j], dt)
    return (centre - radius[:, i] - radius[:, j]).min(axis=1)


@pytest.mark.parametrize("randomize_radius", [False, True])
def test_orca_humans_do_not_collide_with_each_other_over_100_training_episodes(randomize_radius):
    # The robot is invisible, stopped and parked far away, so every episode runs the full 100 steps
    # and only human-human interaction is measured.
    cfg = SimConfig(n_humans=5, robot_visible=False, randomize_human_radius=randomize_radius)
    batch = 25
    worst = np.inf
    steps = 0
    for first in range(0, 100, batch):
        world = CrowdWorld(cfg, OrcaConfig(), batch)
        for slot in range(batch):
            spec = sample_episode(case_rng("train", first + slot), cfg, "train")
            spec.robot_pos, spec.robot_goal = np.array([100.0, 100.0]), np.array([100.0, 110.0])
            world.reset(slot, spec)
        while not world.done.all():
            before = world.state.human_pos.copy()
            world.step(np.zeros((batch, 2)))
            gaps = human_gaps_over_step(before, world.state.human_pos, world.state.human_radius, 0.25)
            worst = min(worst, gaps.min())
            steps += 1
        assert world.steps.min() == 100  # all timed out: the robot never interfered
    assert steps == 4 * 100
    assert worst > -HUMAN_OVERLAP_TOLERANCE_M


def test_orca_humans_reach_their_goals_when_alone():
    cfg = SimConfig(n_humans=1, robot_visible=False)
    spec = sample_episode(case_rng("test", 0), cfg, "test")
    spec.human_pos, spec.human_goal = np.array([[0.0, -3.0]]), np.array([[0.0, 3.0]])
    world = CrowdWorld(cfg, OrcaConfig(), 1)
    world.reset(0, spec)
    for _ in range(40):
        world.step(np.zeros((1, 2)))
    np.testing.assert_allclose(world.state.human_pos[0, 0], [0.0, 3.0], atol=0.05)
    assert np.linalg.norm(world.state.human_vel[0, 0]) <= 1.0 + 1e-6  # never above v_pref


def one_human_toward_the_robot(visible: bool, robot_vel) -> tuple[np.ndarray, bool]:
    """A human walks at a robot standing (or moving) in its way; returns its path and whether they collided."""
    cfg = SimConfig(n_humans=1, robot_visible=visible)
    spec = sample_episode(case_rng("test", 0), cfg, "test")
    spec.robot_pos, spec.robot_goal = np.array([0.0, 0.0]), np.array([0.0, 10.0])
    spec.human_pos, spec.human_goal = np.array([[-3.0, 0.1]]), np.array([[3.0, 0.1]])
    world = CrowdWorld(cfg, OrcaConfig(), 1)
    world.reset(0, spec)
    path = [world.state.human_pos[0, 0].copy()]
    collided = False
    for _ in range(20):
        events = world.step(np.array([robot_vel]))
        path.append(world.state.human_pos[0, 0].copy())
        collided |= bool(events.collision[0])
        if world.done[0]:
            break
    return np.array(path), collided


def test_humans_avoid_a_visible_robot_and_walk_into_an_invisible_one():
    visible_path, visible_hit = one_human_toward_the_robot(True, [0.0, 0.0])
    invisible_path, invisible_hit = one_human_toward_the_robot(False, [0.0, 0.0])
    assert not visible_hit and np.abs(visible_path[:, 1] - 0.1).max() > 0.3  # stepped aside
    assert invisible_hit and np.abs(invisible_path[:, 1] - 0.1).max() < 1e-6  # straight line


def test_invisible_robot_does_not_change_the_humans():
    a, _ = one_human_toward_the_robot(False, [0.0, 0.0])
    b, _ = one_human_toward_the_robot(False, [0.0, 0.1])
    np.testing.assert_array_equal(a[:3], b[:3])


def test_constant_velocity_humans_walk_straight_and_stop_on_the_goal():
    cfg = SimConfig(n_humans=1, human_policy="constant_velocity", robot_visible=True)
    spec = sample_episode(case_rng("test", 0), cfg, "test")
    spec.human_pos, spec.human_goal = np.array([[0.0, -3.0]]), np.array([[0.1, -1.9]])
    world = CrowdWorld(dataclasses.replace(cfg), OrcaConfig(), 1)
    world.reset(0, spec)
    speeds = []
    for _ in range(8):
        world.step(np.zeros((1, 2)))
        speeds.append(np.linalg.norm(world.state.human_vel[0, 0]))
    np.testing.assert_allclose(world.state.human_pos[0, 0], [0.1, -1.9], atol=1e-12)
    np.testing.assert_allclose(speeds[:4], 1.0)  # v_pref until the last partial step
    assert speeds[-1] == 0.0
