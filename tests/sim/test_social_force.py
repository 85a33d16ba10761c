"""The social force model on hand-computed forces."""

import numpy as np
import pytest

from crowdplan.sim import social_force as sf
from crowdplan.sim.obstacles import segments_of


def test_driving_force_relaxes_toward_the_preferred_velocity():
    acc = sf.forces(
        np.zeros((1, 2)),
        np.zeros((1, 2)),
        np.array([[1.0, 0.0]]),
        np.array([0.3]),
        np.zeros((0, 2)),
        np.zeros(0),
        segments_of([]),
    )
    np.testing.assert_allclose(acc, [[1.0 / sf.TAU_S, 0.0]])


def test_repulsion_from_a_human_ahead_and_behind():
    # Two humans 1 m apart (gap 0.4 m): V0/sigma * exp(-0.4/0.3) away from the other, halved from behind.
    pos = np.array([[0.0, 0.0]])
    other = np.array([[1.0, 0.0]])
    expected = sf.V0 / sf.SIGMA_M * np.exp(-0.4 / sf.SIGMA_M)
    ahead = sf.forces(
        pos, np.array([[1.0, 0.0]]), np.array([[1.0, 0.0]]), np.array([0.3]), other, np.array([0.3]), segments_of([])
    )
    np.testing.assert_allclose(ahead, [[-expected, 0.0]], rtol=1e-12)
    behind = sf.forces(
        pos, np.array([[-1.0, 0.0]]), np.array([[-1.0, 0.0]]), np.array([0.3]), other, np.array([0.3]), segments_of([])
    )
    np.testing.assert_allclose(behind, [[-sf.BEHIND_WEIGHT * expected, 0.0]], rtol=1e-12)


def test_wall_force_pushes_away_from_the_nearest_point():
    wall = segments_of([np.array([[-5.0, 1.0], [5.0, 1.0]])])  # 1 m above the centre
    acc = sf.forces(
        np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)), np.array([0.3]), np.zeros((0, 2)), np.zeros(0), wall
    )
    np.testing.assert_allclose(acc, [[0.0, -sf.U0 / sf.R_M * np.exp(-1.0 / sf.R_M)]], rtol=1e-12)


def test_step_velocity_is_capped_and_ends_where_the_substeps_end():
    v = sf.step_velocities(
        np.zeros((1, 2)),
        np.zeros((1, 2)),
        np.array([[1.0, 0.0]]),
        np.array([0.3]),
        np.array([1.0]),
        np.zeros((0, 2)),
        np.zeros((0, 2)),
        np.zeros(0),
        segments_of([]),
        0.25,
    )
    # Relaxation from rest: v(t) = 1 - exp(-t / tau) roughly; the step's mean is well below v_pref and positive.
    assert 0.1 < v[0, 0] < 0.3 and v[0, 1] == pytest.approx(0.0)
    fast = sf.step_velocities(
        np.zeros((1, 2)),
        np.array([[0.9, 0.0]]),
        np.array([[5.0, 0.0]]),
        np.array([0.3]),
        np.array([1.0]),
        np.zeros((0, 2)),
        np.zeros((0, 2)),
        np.zeros(0),
        segments_of([]),
        0.25,
    )
    assert fast[0, 0] <= 1.0 + 1e-12
