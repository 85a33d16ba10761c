"""Obstacle geometry on hand-computed cases: distances, the swept path and inside tests."""

import numpy as np
import pytest

from crowdplan.sim.obstacles import (
    as_obstacle,
    box,
    clearance,
    inside_polygon,
    is_clear,
    nearest_points,
    point_segment_distance,
    segments_of,
    sweep_distance,
)

WALL = np.array([[[0.0, -1.0], [0.0, 1.0]]])  # a thin wall on the y axis


def test_point_segment_distance_to_the_segment_and_past_its_ends():
    d = point_segment_distance(np.array([[0.5, 0.0], [0.0, 3.0], [-3.0, -5.0]]), WALL)
    np.testing.assert_allclose(d[:, 0], [0.5, 2.0, 5.0])
    np.testing.assert_allclose(nearest_points(np.array([2.0, 0.25]), WALL)[0], [0.0, 0.25])


def test_sweep_through_a_thin_wall_is_zero_although_both_ends_are_clear():
    start, end = np.array([-0.5, 0.0]), np.array([0.5, 0.0])
    assert point_segment_distance(start, WALL)[0] == pytest.approx(0.5)
    assert point_segment_distance(end, WALL)[0] == pytest.approx(0.5)
    assert sweep_distance(start, end, WALL)[0] == 0.0


def test_sweep_beside_a_wall_is_the_nearest_endpoint_distance():
    # Path along x at y = 2 passes 1 m above the wall's top end (0, 1).
    d = sweep_distance(np.array([[-1.0, 2.0]]), np.array([[1.0, 2.0]]), WALL)
    np.testing.assert_allclose(d, [[1.0]])
    # Parallel to the wall, 0.4 m to its right: the wall's endpoints are 0.4 m from the path.
    d = sweep_distance(np.array([0.4, -3.0]), np.array([0.4, 3.0]), WALL)
    np.testing.assert_allclose(d, [0.4])
    # A path that stops still has the plain point distance.
    np.testing.assert_allclose(sweep_distance(np.array([0.7, 0.0]), np.array([0.7, 0.0]), WALL), [0.7])


def test_polygons_are_made_counter_clockwise_and_closed():
    clockwise = [[0, 0], [0, 1], [1, 1], [1, 0]]
    v = as_obstacle(clockwise)
    x, y = v[:, 0], v[:, 1]
    assert np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0
    segs = segments_of([v, np.array([[5.0, 5.0], [6.0, 5.0]])])
    assert segs.shape == (5, 2, 2)
    np.testing.assert_allclose(segs[3, 1], segs[0, 0])  # the polygon closes
    with pytest.raises(ValueError):
        as_obstacle([[0, 0], [1, 1], [2, 2]])  # no area
    with pytest.raises(ValueError):
        as_obstacle([[0, 0]])


def test_inside_and_clearance_of_a_box():
    b = box(0.0, 0.0, 2.0, 1.0)
    pts = np.array([[0.0, 0.0], [0.9, 0.4], [1.5, 0.0], [0.0, 0.6]])
    np.testing.assert_array_equal(inside_polygon(pts, b), [True, True, False, False])
    c = clearance(pts, [b], segments_of([b]))
    np.testing.assert_allclose(c, [-0.5, -0.1, 0.5, 0.1])
    assert not is_clear(pts[:1], [b], segments_of([b]), 0.0)  # inside, however far from the edges
    assert is_clear(pts[2:3], [b], segments_of([b]), 0.45) and not is_clear(pts[2:3], [b], segments_of([b]), 0.55)
