import numpy as np

from crowdplan import types as T
from crowdplan.policies.features import joint_state, joint_state_row, value_features


def _robot(px, py, gx, gy, vx=0.0, vy=0.0):
    r = np.zeros(T.ROBOT_DIM)
    r[[T.R_PX, T.R_PY, T.R_VX, T.R_VY, T.R_RADIUS, T.R_GX, T.R_GY, T.R_VPREF]] = [px, py, vx, vy, 0.3, gx, gy, 1.0]
    return r


def test_robot_centric_frame_puts_goal_on_x_axis_and_sorts_humans():
    robot = _robot(1.0, 1.0, 1.0, 5.0, vx=0.0, vy=1.0)  # goal straight "up": rotation by 90 degrees
    humans = np.array([[1.0, 4.0, 1.0, 0.0, 0.3], [2.0, 1.0, 0.0, 0.0, 0.3]])  # far one first
    js = joint_state(robot, humans)
    assert js.shape == (9 + 10,)
    np.testing.assert_allclose(js[[T.R_PX, T.R_PY]], [0.0, 0.0])
    np.testing.assert_allclose(js[T.R_GX], 4.0)  # distance to goal
    np.testing.assert_allclose(js[[T.R_VX, T.R_VY]], [1.0, 0.0], atol=1e-12)  # moving toward the goal
    # nearest human (at (2,1): one metre to the robot's right) comes first: rotated to (0, -1)
    np.testing.assert_allclose(js[9:11], [0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(js[14:16], [3.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(js[16:18], [0.0, -1.0], atol=1e-12)  # its velocity (1,0) rotated


def test_features_are_invariant_to_rotating_the_whole_scene():
    rng = np.random.default_rng(0)
    robot = _robot(-4.0, 0.0, 4.0, 0.0, 0.5, 0.1)
    humans = np.column_stack([rng.normal(size=(5, 4)), np.full(5, 0.3)])
    a = 0.7
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    r2, h2 = robot.copy(), humans.copy()
    for i, j in ((T.R_PX, T.R_PY), (T.R_VX, T.R_VY), (T.R_GX, T.R_GY)):
        r2[[i, j]] = rot @ robot[[i, j]]
    for i, j in ((T.H_PX, T.H_PY), (T.H_VX, T.H_VY)):
        h2[:, [i, j]] = humans[:, [i, j]] @ rot.T
    skip = [T.R_THETA]  # theta is the robot's own heading, not rotated here
    keep = [k for k in range(9 + 25) if k not in skip]
    np.testing.assert_allclose(joint_state(robot, humans)[keep], joint_state(r2, h2)[keep], atol=1e-9)
    v1, v2 = value_features(robot, humans), value_features(r2, h2)
    np.testing.assert_allclose(np.delete(v1, 2), np.delete(v2, 2), atol=1e-9)


def test_heading_feature_can_be_zeroed_for_holonomic_robots():
    robot = _robot(0.0, 0.0, 4.0, 0.0, 0.0, 1.0)
    robot[T.R_THETA] = 1.0
    humans = np.array([[1.0, 1.0, 0.0, 0.0, 0.3]])
    with_heading, without = value_features(robot, humans), value_features(robot, humans, heading=False)
    assert with_heading[2] == 1.0 and without[2] == 0.0
    np.testing.assert_array_equal(np.delete(with_heading, 2), np.delete(without, 2))


def test_the_single_robot_encoding_is_the_batched_one():
    rng = np.random.default_rng(3)
    for n in (0, 1, 5, 12):
        for _ in range(20):
            robot = _robot(*rng.uniform(-5, 5, size=4), *rng.normal(size=2))
            robot[T.R_THETA] = rng.uniform(-10, 10)
            humans = np.column_stack([rng.uniform(-5, 5, size=(n, 4)), rng.uniform(0.2, 0.4, size=n)])
            if n > 1:
                humans[1, :2] = humans[0, :2]  # a distance tie keeps the input order, as argsort(stable) does
            np.testing.assert_allclose(joint_state_row(robot, humans), joint_state(robot, humans), atol=1e-12)


def test_mirror_signs_are_built_once_per_width_and_cannot_be_altered():
    import pytest

    from crowdplan.policies.features import mirror_signs

    signs = mirror_signs(6 + 7 * 5)
    assert mirror_signs(6 + 7 * 5) is signs
    with pytest.raises(ValueError):
        signs[0] = -1.0
    assert signs[0] == 1.0
