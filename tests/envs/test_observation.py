"""The robot-centric observation: goal frame, invariant to where the scene lies, actions read in the same frame."""

import numpy as np
import pytest

from crowdplan import types as T
from crowdplan.config import load_config
from crowdplan.envs.crowd_env import CrowdNavEnv
from crowdplan.envs.observation import (
    CENTRIC_HUMAN_DIM,
    CENTRIC_ROBOT_DIM,
    FLAT,
    ROBOT_CENTRIC,
    STRUCTURED,
    encode_arrays,
    kind_of_space,
    observation_space,
)
from crowdplan.envs.vector_env import CrowdNavVectorEnv
from crowdplan.sim.geometry import rotate_vectors

STRAIGHT_AT_FULL_SPEED = 5  # heading 0 (the goal direction in the robot-centric frame), speed v_pref


def _scene(rng, n=4):
    robot = np.zeros((1, T.ROBOT_DIM))
    robot[0, [T.R_PX, T.R_PY, T.R_VX, T.R_VY]] = rng.normal(size=4)
    robot[0, [T.R_GX, T.R_GY]] = rng.normal(size=2) * 4
    robot[0, [T.R_RADIUS, T.R_VPREF, T.R_THETA]] = 0.3, 1.0, 0.7
    humans = np.zeros((1, n, T.HUMAN_DIM))
    humans[..., [T.H_PX, T.H_PY, T.H_VX, T.H_VY]] = rng.normal(size=(n, 4)) * 3
    humans[..., T.H_RADIUS] = 0.3
    return robot, humans


def _moved(robot, humans, angle, shift):
    """The same scene turned by ``angle`` about the origin and shifted by ``shift`` (headings turn too)."""
    r, h = robot.copy(), humans.copy()
    for cols, arr, pos in (
        ([T.R_PX, T.R_PY], r, True),
        ([T.R_GX, T.R_GY], r, True),
        ([T.R_VX, T.R_VY], r, False),
        ([T.H_PX, T.H_PY], h, True),
        ([T.H_VX, T.H_VY], h, False),
    ):
        arr[..., cols] = rotate_vectors(arr[..., cols], angle) + (shift if pos else 0.0)
    r[:, T.R_THETA] += angle
    return r, h


def test_robot_centric_is_the_same_wherever_the_scene_lies_and_however_it_is_turned():
    rng = np.random.default_rng(0)
    robot, humans = _scene(rng)
    base = encode_arrays(robot, humans, ROBOT_CENTRIC)
    assert base.shape == (1, CENTRIC_ROBOT_DIM + CENTRIC_HUMAN_DIM * 4)
    for angle, shift in ((1.3, np.array([2.0, -5.0])), (-2.9, np.array([0.0, 7.0]))):
        moved = encode_arrays(*_moved(robot, humans, angle, shift), ROBOT_CENTRIC)
        np.testing.assert_allclose(moved, base, atol=1e-5)
    assert not np.allclose(encode_arrays(*_moved(robot, humans, 1.3, 0.0), FLAT), encode_arrays(robot, humans, FLAT))


def test_robot_centric_holds_goal_distance_and_humans_nearest_first_in_the_goal_frame():
    robot = np.zeros((1, T.ROBOT_DIM))
    robot[0, [T.R_GX, T.R_GY, T.R_RADIUS, T.R_VPREF, T.R_VY]] = 0.0, 5.0, 0.3, 1.0, 1.0  # goal due north, moving north
    humans = np.zeros((1, 2, T.HUMAN_DIM))
    humans[0, :, [T.H_PX, T.H_PY, T.H_VX, T.H_RADIUS]] = [[-3.0, 1.0], [0.0, 0.0], [0.5, 0.0], [0.3, 0.3]]
    x = encode_arrays(robot, humans, ROBOT_CENTRIC)[0]
    assert x[:5] == pytest.approx([5.0, 1.0, 0.3, 1.0, 0.0])  # distance, v_pref, radius, velocity along x
    nearest, other = x[7:13], x[13:19]
    assert nearest == pytest.approx([0.0, -1.0, 0.0, 0.0, 0.3, 0.4], abs=1e-6)  # (1, 0) east is to the right
    assert other == pytest.approx([0.0, 3.0, 0.0, -0.5, 0.3, 2.4], abs=1e-6)


@pytest.mark.parametrize("scenario", ["circle_crossing", "square_crossing"])
def test_action_zero_heading_goes_straight_to_the_goal_from_any_start(scenario):
    env = CrowdNavEnv(phase="train", observation=ROBOT_CENTRIC, overrides=["sim.n_humans=0"], scenario=scenario)
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        start, goal = env.state.robot_pos[0].copy(), env.state.robot_goal[0].copy()
        obs, *_ = env.step(STRAIGHT_AT_FULL_SPEED)
        step = env.state.robot_pos[0] - start
        heading = (goal - start) / np.linalg.norm(goal - start)
        np.testing.assert_allclose(step, heading * 0.25, atol=1e-9)  # v_pref * dt along the goal direction
        assert obs[3:5] == pytest.approx([1.0, 0.0], abs=1e-6)  # its velocity, seen in the goal frame


def test_vector_env_reads_actions_in_the_same_frame_as_the_single_env():
    venv = CrowdNavVectorEnv(3, observation=ROBOT_CENTRIC, overrides=["sim.n_humans=2"])
    obs, _ = venv.reset(seed=4)
    singles = [CrowdNavEnv(observation=ROBOT_CENTRIC, overrides=["sim.n_humans=2"]) for _ in range(3)]
    single_obs = [e.reset(seed=4 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.stack(single_obs))
    for action in (STRAIGHT_AT_FULL_SPEED, 17, 44):
        obs, *_ = venv.step(np.full(3, action))
        np.testing.assert_array_equal(obs, np.stack([e.step(action)[0] for e in singles]))


def test_kind_of_space_tells_each_kind_apart():
    sim = load_config().sim
    for kind in (FLAT, STRUCTURED, ROBOT_CENTRIC):
        assert kind_of_space(observation_space(kind, sim)) == kind
