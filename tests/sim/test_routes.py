"""Routes around obstacles and the wall rule for humans whose model does not treat walls as hard."""

import numpy as np

from crowdplan.sim.obstacles import box, segments_of, sweep_distance
from crowdplan.sim.routes import RouteGraph, clear_path, keep_out_of_walls


def test_route_goes_round_a_pillar_and_every_leg_is_clear():
    pillar = [box(0.0, 0.0, 1.0, 1.0)]
    segs = segments_of(pillar)
    graph = RouteGraph(pillar, segs, 0.3)
    start, goal = np.array([-3.0, 0.0]), np.array([3.0, 0.0])
    assert not clear_path(start, goal, 0.3, segs)
    route = graph.route(start, goal)
    np.testing.assert_allclose(route[-1], goal)
    legs = np.concatenate([start[None], route])
    assert clear_path(legs[:-1], legs[1:], 0.3, segs).all()
    length = np.linalg.norm(np.diff(legs, axis=0), axis=1).sum()
    assert 6.0 < length < 7.0  # a short detour, not a wander


def test_no_route_out_of_a_closed_room_and_a_straight_route_when_clear():
    room = [
        np.array([[-3.0, -3.0], [0.0, -3.0]]),
        np.array([[0.0, -3.0], [0.0, 3.0]]),
        np.array([[0.0, 3.0], [-3.0, 3.0]]),
        np.array([[-3.0, 3.0], [-3.0, -3.0]]),
    ]
    graph = RouteGraph(room, segments_of(room), 0.3)
    assert graph.route(np.array([-2.0, 0.0]), np.array([2.0, 0.0])) is None
    np.testing.assert_allclose(graph.route(np.array([-2.0, 0.0]), np.array([-1.0, 2.0])), [[-1.0, 2.0]])


def test_a_doorway_narrower_than_the_agent_has_no_route():
    half = 0.25  # a 0.5 m door; a 0.3 m radius disc is 0.6 m wide
    walls = [
        np.array([[0.0, -5.0], [0.0, -half]]),
        np.array([[0.0, half], [0.0, 5.0]]),
        np.array([[-5.0, -5.0], [5.0, -5.0]]),
        np.array([[5.0, -5.0], [5.0, 5.0]]),
        np.array([[5.0, 5.0], [-5.0, 5.0]]),
        np.array([[-5.0, 5.0], [-5.0, -5.0]]),
    ]
    start, goal = np.array([-2.0, 0.0]), np.array([2.0, 0.0])
    assert RouteGraph(walls, segments_of(walls), 0.3).route(start, goal) is None
    assert RouteGraph(walls, segments_of(walls), 0.2).route(start, goal) is not None


def test_keep_out_of_walls_slides_along_a_wall_and_never_crosses_it():
    wall = segments_of([np.array([[0.0, -5.0], [0.0, 5.0]])])
    pos = np.array([[-0.5, 0.0], [-3.0, 0.0]])
    vel = np.array([[1.0, 1.0], [1.0, 0.0]])  # the first would reach the wall this step, the second not
    out = keep_out_of_walls(pos, vel, np.array([0.3, 0.3]), wall, 0.25)
    np.testing.assert_allclose(out[0], [0.0, 1.0])  # the component into the wall is removed
    np.testing.assert_allclose(out[1], vel[1])
    assert (sweep_distance(pos, pos + out * 0.25, wall).min(axis=1) >= 0.3).all()
