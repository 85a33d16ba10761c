"""Robot kinematics: what a commanded velocity may be, given the robot's heading.

A holonomic robot takes any velocity up to v_pref. A unicycle robot moves
along its heading and turns at a bounded rate: a moving velocity must point
within ``max_turn`` radians of the current heading (CrowdNav's rotation-limited
robot turns at most pi/4 in a 0.25 s step). Stopping keeps the heading.
"""

from __future__ import annotations

import numpy as np

# Headings within this many radians past the limit are float noise, not violations.
TURN_TOLERANCE_RAD = 1e-6


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def turn_of(velocity: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Signed heading change (...,) that a velocity (..., 2) asks of a robot heading ``theta``."""
    v = np.asarray(velocity, dtype=float)
    return wrap_angle(np.arctan2(v[..., 1], v[..., 0]) - theta)


def limit_turn(velocity: np.ndarray, theta: np.ndarray, max_turn: float | None) -> np.ndarray:
    """The velocity with its heading clamped to ``theta +- max_turn``, speed kept (None: unchanged).

    This is how a continuous policy (ORCA, straight line) drives a unicycle robot:
    it turns toward the velocity it wants as fast as the robot allows.
    """
    v = np.asarray(velocity, dtype=float)
    if max_turn is None:
        return v
    speed = np.hypot(v[..., 0], v[..., 1])
    turn = np.clip(turn_of(v, theta), -max_turn, max_turn)
    heading = np.asarray(theta) + turn
    out = np.stack([np.cos(heading) * speed, np.sin(heading) * speed], axis=-1)
    return np.where((speed > 1e-9)[..., None], out, v)


def turn_violation(velocity: np.ndarray, theta: np.ndarray, max_turn: float) -> np.ndarray:
    """How far (rad, >= 0) each moving velocity's turn exceeds the limit; 0 for stops."""
    v = np.asarray(velocity, dtype=float)
    moving = np.hypot(v[..., 0], v[..., 1]) > 1e-9
    excess = np.abs(turn_of(v, theta)) - max_turn
    return np.where(moving & (excess > TURN_TOLERANCE_RAD), excess, 0.0)
