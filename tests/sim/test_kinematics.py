"""Unicycle kinematics: the turn limit, as a clamp for continuous policies and as a check in the world."""

import dataclasses
import math

import numpy as np
import pytest

from crowdplan.config import ConfigError, OrcaConfig, SimConfig, load_config
from crowdplan.sim import CrowdWorld
from crowdplan.sim.kinematics import limit_turn, turn_of, turn_violation
from crowdplan.sim.world import ActionError

UNICYCLE = SimConfig(human_policy="constant_velocity", n_humans=1, kinematics="unicycle")


def test_turn_of_is_signed_and_wrapped():
    theta = np.array([0.0, math.pi - 0.1, -math.pi + 0.1])
    vel = np.array([[0.0, 1.0], [-1.0, -0.1], [-1.0, 0.1]])  # +pi/2; across the +-pi seam both ways
    np.testing.assert_allclose(turn_of(vel, theta), [math.pi / 2, 0.1 + math.atan(0.1), -(0.1 + math.atan(0.1))])


def test_limit_turn_clamps_heading_keeps_speed_and_leaves_stops_and_holonomic_alone():
    vel = np.array([[0.0, 0.6], [0.5, 0.1], [0.0, 0.0]])
    theta = np.zeros(3)
    out = limit_turn(vel, theta, math.pi / 4)
    np.testing.assert_allclose(out[0], 0.6 * np.array([math.cos(math.pi / 4), math.sin(math.pi / 4)]))
    np.testing.assert_allclose(out[1], vel[1])  # inside the limit: unchanged
    np.testing.assert_array_equal(out[2], [0.0, 0.0])
    np.testing.assert_array_equal(limit_turn(vel, theta, None), vel)
    assert np.all(turn_violation(out, theta, math.pi / 4) == 0.0)
    assert turn_violation(vel, theta, math.pi / 4)[0] == pytest.approx(math.pi / 4)


@pytest.mark.parametrize("batch_size", [1, 2])  # the one-slot fast path and the batched path
def test_world_rejects_a_turn_past_the_limit_and_accepts_one_at_it(spec_factory, batch_size):
    spec = spec_factory([0.0, 0.0], [4.0, 0.0], [[-3.0, 3.0]], [[-3.0, 3.0]])  # robot faces +x
    world = CrowdWorld(UNICYCLE, OrcaConfig(), batch_size)
    for slot in range(batch_size):
        world.reset(slot, spec)
    with pytest.raises(ActionError, match="turn at most 0.785 rad"):
        world.step(np.tile([0.0, 1.0], (batch_size, 1)))  # a quarter turn in one step
    edge = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4)]) * 0.8
    world.step(np.tile(edge, (batch_size, 1)))
    np.testing.assert_allclose(world.state.robot_theta, math.pi / 4)
    np.testing.assert_allclose(world.state.robot_pos, np.tile(edge * 0.25, (batch_size, 1)))
    world.step(np.zeros((batch_size, 2)))  # stopping keeps the heading
    np.testing.assert_allclose(world.state.robot_theta, math.pi / 4)
    world.step(np.tile([0.0, 1.0], (batch_size, 1)))  # now a quarter turn from +x is within pi/4 of the heading


def test_holonomic_world_takes_any_direction(spec_factory):
    spec = spec_factory([0.0, 0.0], [4.0, 0.0], [[-3.0, 3.0]], [[-3.0, 3.0]])
    world = CrowdWorld(dataclasses.replace(UNICYCLE, kinematics="holonomic"), OrcaConfig(), 1)
    world.reset(0, spec)
    world.step(np.array([[-1.0, 0.0]]))
    np.testing.assert_allclose(world.state.robot_theta, math.pi)


def test_turn_limit_config_is_validated():
    assert load_config(overrides=["sim.kinematics=unicycle"]).sim.turn_limit == pytest.approx(math.pi / 4)
    assert load_config().sim.turn_limit is None
    with pytest.raises(ConfigError, match="sim.max_turn_rad"):
        load_config(overrides=["sim.kinematics=unicycle", "sim.max_turn_rad=0"])
    with pytest.raises(ConfigError, match="sim.kinematics"):
        load_config(overrides=["sim.kinematics=bicycle"])
