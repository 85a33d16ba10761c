"""Vectorised geometry used by the simulator and by lookahead models."""

from __future__ import annotations

import numpy as np


def closest_approach(rel_pos: np.ndarray, rel_vel: np.ndarray, duration_s: float) -> np.ndarray:
    """Smallest centre distance of a linear relative motion over ``[0, duration_s]``.

    Two agents that both move at constant velocity during a step have relative
    position ``rel_pos + rel_vel * t``. Checking only the end of the step lets a
    fast crossing tunnel through a human; this checks the whole segment.

    Args:
        rel_pos: relative positions at the start of the step, shape ``(..., 2)``.
        rel_vel: relative velocities over the step, shape ``(..., 2)``.
        duration_s: length of the step.

    Returns:
        Minimum distances, shape ``(...)``.
    """
    speed_sq = np.einsum("...i,...i->...", rel_vel, rel_vel)
    along = -np.einsum("...i,...i->...", rel_pos, rel_vel)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(speed_sq > 0.0, along / np.where(speed_sq > 0.0, speed_sq, 1.0), 0.0)
    t = np.clip(t, 0.0, duration_s)
    nearest = rel_pos + rel_vel * t[..., None]
    return np.sqrt(np.einsum("...i,...i->...", nearest, nearest))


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
    rel_pos = robot_pos[..., None, :] - human_pos
    rel_vel = robot_vel[..., None, :] - human_vel
    centre = closest_approach(rel_pos, rel_vel, duration_s)
    return centre - robot_radius[..., None] - human_radius


def preferred_velocity(pos: np.ndarray, goal: np.ndarray, v_pref: np.ndarray) -> np.ndarray:
    """Velocity toward the goal at ``v_pref``, slowing linearly inside the last metre.

    This is the goal-seeking preference CrowdNav's ORCA agents use (for
    ``v_pref = 1`` identical); it lets agents settle on their goals.
    """
    delta = goal - pos
    dist = np.sqrt(np.einsum("...i,...i->...", delta, delta))
    speed = np.minimum(v_pref, dist)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(dist > 1e-9, speed / np.where(dist > 1e-9, dist, 1.0), 0.0)
    return delta * scale[..., None]
