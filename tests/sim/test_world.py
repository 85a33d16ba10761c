"""CrowdWorld: events over the whole step, velocity checks, the time limit and finished slots."""

import dataclasses

import numpy as np
import pytest

from crowdplan.config import OrcaConfig, SimConfig
from crowdplan.sim import CrowdWorld
from crowdplan.sim.world import ActionError
from crowdplan.types import H_RADIUS, H_VX, R_GX, R_PX, R_THETA, R_VPREF, ROBOT_DIM

CONSTANT = SimConfig(human_policy="constant_velocity", n_humans=1)


def world_with(spec, cfg=CONSTANT, batch_size=1):
    world = CrowdWorld(dataclasses.replace(cfg, n_humans=spec.n_humans), OrcaConfig(), batch_size)
    for slot in range(batch_size):
        world.reset(slot, spec)
    return world


@pytest.mark.parametrize("batch_size", [1, 3])  # the one-slot fast path and the batched path
def test_fast_crossing_collides_although_both_ends_of_the_step_are_clear(spec_factory, batch_size):
    # Robot east at v_pref = 1 m/s and a constant-velocity human west at 1 m/s pass with 0.57 m between centres,
    # less than the radii 0.3 + 0.3, in the middle of a 0.25 s step; at its start and end they are 0.622 m apart.
    spec = spec_factory([-0.125, 0.0], [4.0, 0.0], [[0.125, 0.57]], [[-10.0, 0.57]])
    world = world_with(spec, batch_size=batch_size)
    start_gap = np.linalg.norm(world.state.robot_pos - world.state.human_pos[:, 0], axis=1) - 0.6
    events = world.step(np.tile([1.0, 0.0], (batch_size, 1)))
    end_gap = np.linalg.norm(world.state.robot_pos - world.state.human_pos[:, 0], axis=1) - 0.6
    assert np.all(start_gap > 0.02) and np.all(end_gap > 0.02)
    np.testing.assert_allclose(world.state.robot_pos, np.tile([0.125, 0.0], (batch_size, 1)), atol=1e-12)
    np.testing.assert_allclose(world.state.human_pos[:, 0], np.tile([-0.125, 0.57], (batch_size, 1)), atol=1e-12)
    assert events.collision.all() and world.done.all()
    np.testing.assert_allclose(events.min_separation_m, 0.57 - 0.6, atol=1e-12)
    assert not events.reached_goal.any() and not events.timeout.any()


@pytest.mark.parametrize("batch_size", [1, 2])
def test_near_miss_is_no_collision_and_reports_the_gap(spec_factory, batch_size):
    spec = spec_factory([-0.125, 0.0], [4.0, 0.0], [[0.125, 0.65]], [[-10.0, 0.65]])
    world = world_with(spec, batch_size=batch_size)
    events = world.step(np.tile([1.0, 0.0], (batch_size, 1)))
    assert not events.collision.any() and not world.done.any()
    np.testing.assert_allclose(events.min_separation_m, 0.05, atol=1e-12)


@pytest.mark.parametrize("batch_size", [1, 2])
def test_goal_reached_within_robot_radius_then_the_slot_is_frozen(spec_factory, batch_size):
    spec = spec_factory([0.0, 0.0], [0.7, 0.0], [[-3.0, 3.0]], [[-3.0, 3.0]])  # a human standing on its goal
    world = world_with(spec, batch_size=batch_size)
    vel = np.tile([1.0, 0.0], (batch_size, 1))
    assert not world.step(vel).reached_goal.any()  # 0.45 m from the goal: outside the 0.3 m radius
    events = world.step(vel)  # 0.2 m from the goal
    assert events.reached_goal.all() and world.done.all() and not events.collision.any()
    frozen = world.state.copy()
    events = world.step(vel * 0.5)
    assert not (events.collision.any() or events.reached_goal.any() or events.timeout.any())
    assert np.all(np.isinf(events.min_separation_m))
    np.testing.assert_array_equal(world.state.robot_pos, frozen.robot_pos)
    np.testing.assert_array_equal(world.state.robot_vel, frozen.robot_vel)
    np.testing.assert_array_equal(world.state.human_pos, frozen.human_pos)
    np.testing.assert_array_equal(world.steps, 2)
    np.testing.assert_array_equal(world.state.time_s, 0.5)


def test_only_finished_slots_freeze_in_a_batch(spec_factory):
    near = spec_factory([0.0, 0.0], [0.2, 0.0], [[-3.0, 3.0]], [[-3.0, 3.0]])
    far = spec_factory([0.0, 0.0], [4.0, 0.0], [[-3.0, 3.0]], [[-3.0, 3.0]])
    world = CrowdWorld(CONSTANT, OrcaConfig(), 2)
    world.reset(0, near)
    world.reset(1, far)
    events = world.step(np.array([[0.0, 0.0], [1.0, 0.0]]))  # slot 0 is already on its goal
    np.testing.assert_array_equal(events.reached_goal, [True, False])
    events = world.step(np.array([[1.0, 0.0], [1.0, 0.0]]))
    np.testing.assert_array_equal(world.steps, [1, 2])
    np.testing.assert_allclose(world.state.robot_pos, [[0.0, 0.0], [0.5, 0.0]])
    assert np.isinf(events.min_separation_m[0]) and np.isfinite(events.min_separation_m[1])


@pytest.mark.parametrize("batch_size", [1, 2])
def test_timeout_at_exactly_100_steps_and_25_seconds(spec_factory, batch_size):
    spec = spec_factory([0.0, 0.0], [4.0, 0.0])
    world = CrowdWorld(SimConfig(n_humans=0), OrcaConfig(), batch_size)
    for slot in range(batch_size):
        world.reset(slot, spec)
    stop = np.zeros((batch_size, 2))
    assert SimConfig().max_steps == 100
    for _ in range(99):
        events = world.step(stop)
        assert not world.done.any() and not events.timeout.any()
    events = world.step(stop)
    assert events.timeout.all() and world.done.all()
    assert not events.collision.any() and not events.reached_goal.any()
    np.testing.assert_array_equal(world.steps, 100)
    np.testing.assert_array_equal(world.state.time_s, 25.0)


def test_collision_on_the_last_step_is_a_collision_not_a_timeout(spec_factory):
    spec = spec_factory([0.0, 0.0], [4.0, 0.0], [[0.9, 0.0]], [[0.9, 0.0]])
    world = world_with(spec)
    for _ in range(99):
        world.step(np.zeros((1, 2)))
    events = world.step(np.array([[1.0, 0.0]]))  # 0.9 -> 0.65 m apart: still clear of 0.6 m
    assert events.timeout[0] and not events.collision[0]
    world.reset(0, spec_factory([0.0, 0.0], [4.0, 0.0], [[0.8, 0.0]], [[0.8, 0.0]]))
    for _ in range(99):
        world.step(np.zeros((1, 2)))
    events = world.step(np.array([[1.0, 0.0]]))  # 0.8 -> 0.55 m < 0.6 m
    assert events.collision[0] and not events.timeout[0]


@pytest.mark.parametrize("batch_size", [1, 2])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_velocities_are_rejected(spec_factory, batch_size, bad):
    world = world_with(spec_factory([0.0, 0.0], [4.0, 0.0], [[-3.0, 3.0]], [[3.0, -3.0]]), batch_size=batch_size)
    vel = np.zeros((batch_size, 2))
    vel[-1, 1] = bad
    with pytest.raises(ActionError, match="NaN or infinity"):
        world.step(vel)
    np.testing.assert_array_equal(world.steps, 0)  # nothing moved


@pytest.mark.parametrize("batch_size", [1, 2])
def test_speeds_above_v_pref_are_rejected_and_float_excess_is_clipped(spec_factory, batch_size):
    world = world_with(spec_factory([0.0, 0.0], [4.0, 0.0], [[-3.0, 3.0]], [[3.0, -3.0]]), batch_size=batch_size)
    with pytest.raises(ActionError, match=r"robot speed 1\.5000 m/s exceeds v_pref 1\.0000") as err:
        world.step(np.tile([0.9, 1.2], (batch_size, 1)))
    assert "\n" not in str(err.value)
    np.testing.assert_array_equal(world.steps, 0)
    world.step(np.tile([1.0 + 1e-6, 0.0], (batch_size, 1)))  # within the tolerance for float32 ORCA output
    np.testing.assert_array_equal(world.state.robot_vel, np.tile([1.0, 0.0], (batch_size, 1)))
    np.testing.assert_array_equal(world.state.robot_pos, np.tile([0.25, 0.0], (batch_size, 1)))


def test_clipping_is_the_same_in_the_one_slot_and_the_batched_path(spec_factory):
    spec = spec_factory([0.0, 0.0], [4.0, 0.0], [[-3.0, 3.0]], [[3.0, -3.0]])
    one, two = world_with(spec), world_with(spec, batch_size=2)
    rng = np.random.default_rng(0)
    for _ in range(20):
        angle = rng.uniform(0, 2 * np.pi)
        vel = np.array([np.cos(angle), np.sin(angle)]) * (1.0 + rng.uniform(0, 9e-5))
        one.step(vel[None])
        two.step(np.stack([vel, vel]))
        assert one.state.robot_vel[0].tobytes() == two.state.robot_vel[0].tobytes()
        assert np.hypot(*one.state.robot_vel[0]) <= 1.0 + 1e-15
    assert one.state.robot_pos[0].tobytes() == two.state.robot_pos[1].tobytes()


def test_velocities_of_the_wrong_shape_are_rejected(spec_factory):
    world = world_with(spec_factory([0.0, 0.0], [4.0, 0.0], [[-3.0, 3.0]], [[3.0, -3.0]]), batch_size=2)
    with pytest.raises(ActionError, match=r"shape \(2, 2\)"):
        world.step(np.zeros(2))


def test_finished_slots_may_receive_any_finite_velocity(spec_factory):
    world = CrowdWorld(CONSTANT, OrcaConfig(), 2)
    world.reset(1, spec_factory([0.0, 0.0], [4.0, 0.0], [[-3.0, 3.0]], [[3.0, -3.0]]))
    world.step(np.array([[5.0, 0.0], [1.0, 0.0]]))  # slot 0 was never reset
    np.testing.assert_array_equal(world.steps, [0, 1])


def test_state_does_not_alias_the_callers_velocity_array(spec_factory):
    for batch_size in (1, 2):
        world = world_with(spec_factory([0.0, 0.0], [4.0, 0.0], [[-3.0, 3.0]], [[3.0, -3.0]]), batch_size=batch_size)
        vel = np.tile([1.0, 0.0], (batch_size, 1))
        world.step(vel)
        vel[:] = 0.5
        np.testing.assert_array_equal(world.state.robot_vel[:, 0], 1.0)


def test_heading_follows_the_velocity_and_is_kept_when_stopped(spec_factory):
    world = world_with(spec_factory([0.0, 0.0], [0.0, 4.0], [[-3.0, 3.0]], [[3.0, -3.0]]))
    assert world.state.robot_theta[0] == pytest.approx(np.pi / 2)
    world.step(np.array([[0.0, -0.5]]))
    assert world.state.robot_theta[0] == pytest.approx(-np.pi / 2)
    world.step(np.zeros((1, 2)))
    assert world.state.robot_theta[0] == pytest.approx(-np.pi / 2)


def test_observable_layouts(spec_factory):
    spec = spec_factory([1.0, 2.0], [3.0, 4.0], [[-3.0, 3.0], [2.0, -2.0]], [[3.0, -3.0], [-2.0, 2.0]], 0.4)
    world = world_with(spec)
    world.step(np.array([[0.6, 0.8]]))
    robot, humans = world.state.robot_full(), world.state.humans_observable()
    assert robot.shape == (1, ROBOT_DIM) and humans.shape == (1, 2, 5)
    np.testing.assert_allclose(robot[0], [1.15, 2.2, 0.6, 0.8, 0.3, 3.0, 4.0, 1.0, np.arctan2(0.8, 0.6)])
    assert robot[0, R_PX] == world.state.robot_pos[0, 0] and robot[0, R_GX] == 3.0 and robot[0, R_VPREF] == 1.0
    assert robot[0, R_THETA] == world.state.robot_theta[0]
    h = np.sqrt(0.5)
    np.testing.assert_allclose(humans[0, :, H_VX:], [[h, -h, 0.4], [-h, h, 0.4]])
    assert np.all(humans[0, :, H_RADIUS] == 0.4)


def test_reset_rejects_a_different_number_of_humans(spec_factory):
    world = CrowdWorld(SimConfig(n_humans=2), OrcaConfig(), 1)
    with pytest.raises(ValueError, match="episode has 1 humans but the world was built for 2"):
        world.reset(0, spec_factory([0.0, 0.0], [4.0, 0.0], [[1.0, 1.0]], [[2.0, 2.0]]))


def test_an_episode_that_never_reaches_the_goal_is_recorded_as_a_timeout_at_25_s():
    from crowdplan.config import load_config
    from crowdplan.policies.base import PolicyOutput
    from crowdplan.rollout import cases_for, run_episodes
    from crowdplan.types import Outcome

    class Stop:
        name = "stop"

        def act(self, obs, rng):
            return PolicyOutput(np.zeros((obs.batch_size, 2)), np.zeros(obs.batch_size, dtype=np.int64))

    cfg = load_config(None, ["sim.n_humans=0"])
    for batch_size in (1, 2):
        recs = run_episodes(cfg, Stop(), cases_for("test", 2), np.random.default_rng(0), batch_size=batch_size)
        for rec in recs:
            assert rec.outcome is Outcome.TIMEOUT and rec.steps == 100 and rec.time_s == 25.0
            assert rec.humans.shape == (101, 0, 5) and np.all(np.isinf(rec.min_separation_m))
            np.testing.assert_array_equal(rec.rewards, 0.0)
