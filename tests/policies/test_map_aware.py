import numpy as np
import pytest
import torch

from crowdplan import types as T
from crowdplan.envs.actions import ActionSet
from crowdplan.errors import CrowdplanError
from crowdplan.policies.a2cmp import A2CMPPolicy
from crowdplan.policies.base import Observation
from crowdplan.policies.map_aware import MapAware
from crowdplan.policies.networks import build_network
from crowdplan.policies.straight import StraightLinePolicy
from crowdplan.sim.obstacles import box


def _inner(seed=0):
    torch.manual_seed(seed)
    return A2CMPPolicy(build_network("attention", 0, 81, (128, 256)), ActionSet()).freeze()


def _robot(pos, goal, theta=0.3):
    r = np.zeros((1, T.ROBOT_DIM))
    r[0, [T.R_PX, T.R_PY]], r[0, [T.R_GX, T.R_GY]] = pos, goal
    r[0, [T.R_RADIUS, T.R_VPREF, T.R_THETA]] = [0.3, 1.0, theta]
    return r


def _humans(n=2):
    h = np.zeros((1, n, T.HUMAN_DIM))
    h[0, :, T.H_PX], h[0, :, T.H_PY], h[0, :, T.H_RADIUS] = np.arange(n) + 1.0, 1.5, 0.3
    return h


def test_in_an_open_scene_it_acts_as_the_inner_policy():
    inner = _inner()
    obs = Observation(_robot([-4.0, 0.0], [4.0, 0.0]), _humans(), 0.25)
    a = inner.act(obs, np.random.default_rng(0))
    b = MapAware(inner, heading=True).act(obs, np.random.default_rng(0))
    np.testing.assert_array_equal(a.velocities, b.velocities)
    np.testing.assert_array_equal(a.action_index, b.action_index)


def test_a_goal_behind_a_pillar_becomes_a_subgoal_round_it_at_the_lookahead():
    pillar = box(0.0, 0.0, 1.0, 1.0)
    obs = Observation(_robot([-3.0, 0.0], [3.0, 0.0]), _humans(), 0.25, obstacle_shapes=((pillar,),))
    wrapper = MapAware(_inner(), lookahead_m=2.5)
    sub = wrapper.subgoals(obs)[0]
    assert abs(sub[1]) > 0.5  # beside the pillar, not through it
    assert np.hypot(*(sub - [-3.0, 0.0])) == pytest.approx(2.5)
    # with the goal in sight the goal stays the goal
    clear = Observation(_robot([-3.0, 2.0], [3.0, 2.0]), _humans(), 0.25, obstacle_shapes=((pillar,),))
    np.testing.assert_array_equal(wrapper.subgoals(clear)[0], [3.0, 2.0])


def test_obstacle_edges_join_the_crowd_and_padding_repeats_the_nearest_edge():
    edges = np.zeros((1, 3, T.HUMAN_DIM))
    edges[0, 0, :2], edges[0, 1, :2] = [0.5, 0.0], [0.0, 2.0]
    mask = np.array([[1.0, 1.0, 0.0]])
    obs = Observation(
        _robot([-1.0, 0.0], [3.0, 0.0]), _humans(), 0.25, obstacles=edges, obstacle_shapes=((),), obstacle_mask=mask
    )
    seen = MapAware(_inner(), edge_radius_m=0.0).view(obs)
    assert seen.humans.shape == (1, 5, T.HUMAN_DIM)
    np.testing.assert_array_equal(seen.humans[0, 2:4], edges[0, :2])
    np.testing.assert_array_equal(seen.humans[0, 4], edges[0, 0])  # the padding row: the nearest edge again
    assert np.all(seen.humans[0, 2:, T.H_VX :] == 0)  # standing, of no size


def test_a_holonomic_robot_shows_the_subgoal_direction_not_its_heading():
    obs = Observation(_robot([0.0, 0.0], [0.0, 4.0], theta=2.9), _humans(), 0.25)
    assert MapAware(_inner()).view(obs).robot[0, T.R_THETA] == pytest.approx(np.pi / 2)
    assert MapAware(_inner(), heading=True).view(obs).robot[0, T.R_THETA] == pytest.approx(2.9)
    unicycle = Observation(obs.robot, obs.humans, 0.25, max_turn_rad=0.5)
    assert MapAware(_inner()).view(unicycle).robot[0, T.R_THETA] == pytest.approx(2.9)
    # whatever the heading, the same decision
    a = MapAware(_inner()).act(obs, np.random.default_rng(0))
    turned = Observation(_robot([0.0, 0.0], [0.0, 4.0], theta=-1.0), _humans(), 0.25)
    b = MapAware(_inner()).act(turned, np.random.default_rng(0))
    np.testing.assert_array_equal(a.velocities, b.velocities)


def test_it_reports_what_the_network_saw_and_refuses_a_fixed_input_policy():
    obs = Observation(_robot([-4.0, 0.0], [4.0, 0.0]), _humans(3), 0.25)
    out = MapAware(_inner()).act(obs, np.random.default_rng(0))
    assert out.extras["seen_robot"].shape == (1, T.ROBOT_DIM)
    assert out.extras["seen_humans"].shape == (1, 3, T.HUMAN_DIM)
    mlp = A2CMPPolicy(build_network("mlp", T.ROBOT_DIM + 5 * T.HUMAN_DIM, 81, (128, 256)), ActionSet())
    for policy in (mlp, StraightLinePolicy()):
        with pytest.raises(CrowdplanError, match="attention model"):
            MapAware(policy)


def test_an_edge_point_is_a_disc_behind_it_whose_surface_is_the_wall():
    edges = np.zeros((1, 2, T.HUMAN_DIM))
    edges[0, 0, :2], edges[0, 1, :2] = [0.0, 0.6], [0.0, -0.6]  # a doorway's jambs
    robot = _robot([-1.0, 0.0], [3.0, 0.0])
    obs = Observation(robot, _humans(), 0.25, obstacles=edges, obstacle_shapes=((),), obstacle_mask=np.ones((1, 2)))
    discs = MapAware(_inner(), edge_radius_m=0.3).view(obs).humans[0, 2:]
    assert np.all(discs[:, T.H_RADIUS] == 0.3)
    gap = np.linalg.norm(discs[:, :2] - robot[0, :2], axis=1) - 0.3
    np.testing.assert_allclose(gap, np.linalg.norm(edges[0, :, :2] - robot[0, :2], axis=1))
    assert abs(discs[0, 1] - discs[1, 1]) - 0.6 > 2 * 0.3  # the discs leave the doorway open for the robot
