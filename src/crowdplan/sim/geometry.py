"""Vectorised geometry used by the simulator and by lookahead models.

These run on tiny arrays many times per step, so they are written for few
numpy calls (no einsum, no pairs of np.where, in-place ufuncs on fresh temporaries);
every result is bit-identical to the plain textbook expressions in the docstrings.
"""

from __future__ import annotations

import numpy as np

_add_reduce = np.add.reduce
_multiply = np.multiply
_sqrt = np.sqrt


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]`` (the last axis has length 2)."""
    return _add_reduce(_multiply(a, b), axis=-1)


def closest_approach(rel_pos: np.ndarray, rel_vel: np.ndarray, duration_s: float) -> np.ndarray:
    """Smallest centre distance of a linear relative motion over ``[0, duration_s]``.

    Two agents that both move at constant velocity during a step have relative
    position ``rel_pos + rel_vel * t``. Checking only the end of the step lets a
    fast crossing tunnel through a human; this checks the whole segment:
    ``t* = clip(-(p . v) / (v . v), 0, duration_s)`` (``t* = 0`` when ``v = 0``)
    and the distance is ``|p + v t*|``.

    Args:
        rel_pos: relative positions at the start of the step, shape ``(..., 2)``.
        rel_vel: relative velocities over the step, shape ``(..., 2)``.
        duration_s: length of the step.

    Returns:
        Minimum distances, shape ``(...)``.
    """
    rel_pos = np.asarray(rel_pos, dtype=float)
    rel_vel = np.asarray(rel_vel, dtype=float)
    speed_sq = _dot(rel_vel, rel_vel)
    moving = speed_sq > 0.0
    # -(p . v) / (v . v), computed as (p . v) / (v . v) and negated: the same float in IEEE arithmetic.
    along = _dot(rel_pos, rel_vel)
    t = np.divide(along, speed_sq, out=np.zeros_like(along), where=moving)
    np.negative(t, out=t)
    np.maximum(t, 0.0, out=t)
    np.minimum(t, duration_s, out=t)
    nearest = _multiply(rel_vel, t[..., None])
    nearest += rel_pos
    return _sqrt(_dot(nearest, nearest))


def min_separation(
    robot_pos: np.ndarray,
    robot_vel: np.ndarray,
    robot_radius: np.ndarray,
    human_pos: np.ndarray,
    human_vel: np.ndarray,
    human_radius: np.ndarray,
    duration_s: float,
) -> np.ndarray:
    """Per-human surface separation (closest approach minus both radii) over a step.

    Shapes: robot ``(..., 2)`` and ``(...)``; humans ``(..., N, 2)`` and ``(..., N)``.
    Returns ``(..., N)``; negative values are collisions.
    """
    robot_pos, robot_vel = np.asarray(robot_pos, dtype=float), np.asarray(robot_vel, dtype=float)
    rel_pos = robot_pos[..., None, :] - human_pos
    rel_vel = robot_vel[..., None, :] - human_vel
    centre = closest_approach(rel_pos, rel_vel, duration_s)
    return centre - np.asarray(robot_radius, dtype=float)[..., None] - human_radius


def preferred_velocity(pos: np.ndarray, goal: np.ndarray, v_pref: np.ndarray) -> np.ndarray:
    """Velocity toward the goal at ``v_pref``, slowing linearly inside the last metre.

    ``(goal - pos) * min(v_pref, d) / d`` with ``d = |goal - pos|`` (zero on the goal).
    This is the goal-seeking preference CrowdNav's ORCA agents use (for
    ``v_pref = 1`` identical); it lets agents settle on their goals.
    """
    delta = np.subtract(goal, pos, dtype=float)
    dist = _sqrt(_dot(delta, delta))
    speed = np.minimum(v_pref, dist)
    scale = np.zeros(speed.shape)
    np.divide(speed, dist, out=scale, where=dist > 1e-9)
    return delta * scale[..., None]


def rotate_vectors(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotate 2-vectors (..., 2) counter-clockwise by ``angle`` (...)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([v[..., 0] * c - v[..., 1] * s, v[..., 0] * s + v[..., 1] * c], axis=-1)
