"""Shared helpers for the simulator tests: hand-built episodes."""

import numpy as np
import pytest

from crowdplan.sim import EpisodeSpec


def make_spec(robot_pos, robot_goal, human_pos=(), human_goal=(), human_radius=0.3, robot_radius=0.3, v_pref=1.0):
    """An episode set up by hand (robot facing its goal)."""
    human_pos = np.asarray(human_pos, dtype=float).reshape(-1, 2)
    human_goal = np.asarray(human_goal, dtype=float).reshape(-1, 2)
    n = len(human_pos)
    robot_pos, robot_goal = np.asarray(robot_pos, dtype=float), np.asarray(robot_goal, dtype=float)
    delta = robot_goal - robot_pos
    return EpisodeSpec(
        robot_pos=robot_pos,
        robot_goal=robot_goal,
        robot_radius_m=robot_radius,
        robot_v_pref=v_pref,
        robot_theta=float(np.arctan2(delta[1], delta[0])),
        human_pos=human_pos,
        human_goal=human_goal,
        human_radius_m=np.full(n, human_radius),
        human_v_pref=np.full(n, 1.0),
    )


@pytest.fixture
def spec_factory():
    return make_spec
