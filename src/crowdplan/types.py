"""The shared vocabulary: outcomes and the feature layouts of states.

Feature layouts are named constants so that no module indexes state arrays by
magic numbers.
"""

from __future__ import annotations

import enum


class Outcome(enum.IntEnum):
    """How an episode ended (or that it has not ended yet)."""

    RUNNING = 0
    SUCCESS = 1
    COLLISION = 2
    TIMEOUT = 3


# Robot full state, paper §II: [px, py, vx, vy, r, gx, gy, v_pref, theta].
ROBOT_FIELDS = ("px", "py", "vx", "vy", "radius", "gx", "gy", "v_pref", "theta")
ROBOT_DIM = len(ROBOT_FIELDS)
R_PX, R_PY, R_VX, R_VY, R_RADIUS, R_GX, R_GY, R_VPREF, R_THETA = range(ROBOT_DIM)

# Human observable state, paper §II: [px, py, vx, vy, r].
HUMAN_FIELDS = ("px", "py", "vx", "vy", "radius")
HUMAN_DIM = len(HUMAN_FIELDS)
H_PX, H_PY, H_VX, H_VY, H_RADIUS = range(HUMAN_DIM)
# A human row with a negative radius is no one: a pedestrian of a replayed scene who has not yet
# come or has left (world.tracks_mode = "scene"), or the padding of a mixed-size minibatch.
ABSENT_RADIUS = -1.0


def joint_state_dim(n_humans: int) -> int:
    """Length of the paper's flat joint state: 9 + 5 N."""
    return ROBOT_DIM + HUMAN_DIM * n_humans
