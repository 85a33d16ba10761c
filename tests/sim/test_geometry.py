"""Closest approach, surface separation and the goal-seeking preferred velocity, on hand-computed cases."""

import math

import numpy as np
import pytest

from crowdplan.sim.geometry import closest_approach, min_separation, preferred_velocity


@pytest.mark.parametrize(
    ("rel_pos", "rel_vel", "duration", "expected"),
    [
        ((3.0, 4.0), (0.0, 0.0), 1.0, 5.0),  # no relative motion: the start distance
        ((-2.0, 1.0), (1.0, 0.0), 5.0, 1.0),  # passes x = 0 at t = 2 < 5: perpendicular distance
        ((-2.0, 1.0), (1.0, 0.0), 1.0, math.hypot(1.0, 1.0)),  # nearest point after the step: end of step
        ((2.0, 0.0), (1.0, 0.0), 1.0, 2.0),  # moving apart: the start
        ((-4.0, 0.0), (4.0, 0.0), 1.0, 0.0),  # head on: they meet exactly at the end of the step
        ((-1.0, -1.0), (1.0, 1.0), 0.25, math.hypot(0.75, 0.75)),  # diagonal approach, cut at 0.25 s
        ((0.0, 0.0), (1.0, 2.0), 1.0, 0.0),  # starting on top of each other
    ],
)
def test_closest_approach_hand_computed(rel_pos, rel_vel, duration, expected):
    got = closest_approach(np.array(rel_pos), np.array(rel_vel), duration)
    assert got.shape == ()
    assert got == pytest.approx(expected, abs=1e-12)


def test_fast_crossing_is_caught_where_an_end_of_step_check_misses_it():
    # A robot 1 m left of a human crosses to 1 m right of it within one 0.25 s step (8 m/s relative speed).
    rel_pos, rel_vel, dt = np.array([-1.0, 0.1]), np.array([8.0, 0.0]), 0.25
    start = np.linalg.norm(rel_pos)
    end = np.linalg.norm(rel_pos + rel_vel * dt)
    assert start > 0.6 and end > 0.6  # both ends clear of a 0.6 m contact distance
    assert closest_approach(rel_pos, rel_vel, dt) == pytest.approx(0.1)  # but the segment passes 0.1 m away


def test_closest_approach_broadcasts_over_leading_axes():
    rel_pos = np.array([[[-2.0, 1.0], [3.0, 4.0]], [[2.0, 0.0], [-1.0, -1.0]]])
    rel_vel = np.array([[[1.0, 0.0], [0.0, 0.0]], [[1.0, 0.0], [1.0, 1.0]]])
    got = closest_approach(rel_pos, rel_vel, 5.0)
    np.testing.assert_allclose(got, [[1.0, 5.0], [2.0, 0.0]], atol=1e-12)


def test_min_separation_subtracts_both_radii_per_human():
    robot_pos = np.array([[0.0, 0.0]])
    robot_vel = np.array([[1.0, 0.0]])
    human_pos = np.array([[[2.0, 0.5], [-3.0, 0.0]]])
    human_vel = np.array([[[-1.0, 0.0], [0.0, 0.0]]])
    gaps = min_separation(robot_pos, robot_vel, np.array([0.3]), human_pos, human_vel, np.array([[0.2, 0.4]]), 1.0)
    # Human 0 closes at 2 m/s from 2 m: after 1 s it is level at 0.5 m lateral distance. Human 1 recedes: 3 m.
    np.testing.assert_allclose(gaps, [[0.5 - 0.5, 3.0 - 0.7]], atol=1e-12)


def test_preferred_velocity_is_v_pref_far_away_and_slows_within_the_last_metre():
    pos = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]])
    goal = np.array([[3.0, 4.0], [0.0, 0.5], [1.0, 1.0]])
    v = preferred_velocity(pos, goal, np.array([1.0, 1.0, 1.0]))
    np.testing.assert_allclose(v, [[0.6, 0.8], [0.0, 0.5], [0.0, 0.0]], atol=1e-12)
    v = preferred_velocity(pos[:1], goal[:1], np.array([2.0]))
    np.testing.assert_allclose(v, [[1.2, 1.6]], atol=1e-12)
