import numpy as np

from crowdplan import types as T
from crowdplan.config import load_config
from crowdplan.policies.base import Observation
from crowdplan.policies.registry import make_policy


def test_straight_line_heads_for_the_goal_at_v_pref_and_slows_on_arrival():
    robot = np.zeros((2, T.ROBOT_DIM))
    robot[:, [T.R_RADIUS, T.R_VPREF]] = [0.3, 1.0]
    robot[0, [T.R_PX, T.R_PY, T.R_GX, T.R_GY]] = [0.0, 0.0, 3.0, 4.0]  # 5 m away
    robot[1, [T.R_PX, T.R_PY, T.R_GX, T.R_GY]] = [1.0, 1.0, 1.0, 1.5]  # 0.5 m away
    pol = make_policy("straight", load_config())
    out = pol.act(Observation(robot, np.zeros((2, 0, T.HUMAN_DIM)), 0.25), np.random.default_rng(0))
    np.testing.assert_allclose(out.velocities, [[0.6, 0.8], [0.0, 0.5]])
    assert (out.action_index == -1).all()
