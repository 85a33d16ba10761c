"""The social force model (Helbing and Molnár 1995), written here for an externally driven robot.

Why not a library: JuPedSim 1.4.2 owns its agents (an agent's position has no
setter, so the robot cannot be moved from outside each step), wants an
iteration of 0.01 s, and imports shapely and declares PySide6 and VTK;
PySocialForce 1.1.2 needs numba and scipy (neither is a dependency here), keeps
its own pedestrian state and samples obstacles into points. See docs/world.md.

Forces per unit mass, each human i:

- driving: ``(v_pref_vel_i - v_i) / tau`` with ``tau = 0.5 s``;
- from every other agent j (humans and the visible robot):
  ``w(phi) * (V0 / sigma) * exp(-b_ij / sigma) * n_ji``, with ``b_ij`` the gap
  between the two discs, ``V0 = 2.1 m^2/s^2``, ``sigma = 0.3 m`` and the
  field-of-view weight ``w = 1`` for agents ahead, ``c = 0.5`` behind;
- from every obstacle edge within 3 m: ``(U0 / R) * exp(-d_iW / R) * n_Wi`` with
  ``U0 = 10 m^2/s^2``, ``R = 0.2 m`` and ``d_iW`` the distance from the centre to
  the edge's nearest point, as in the paper.

The parameters are those of Helbing and Molnár, Phys. Rev. E 51, 4282 (1995).
Between agents they used an elliptical potential of centre distances and the
other's step; this uses the gap between the discs instead (as Helbing, Farkas
and Vicsek 2000 do), so that discs of the simulator's radii keep apart. With
the gap also for walls (tried first) a human kept a metre off every pillar and
dawdled at corners, so walls use the paper's centre distance; walls are hard in
any case (:func:`crowdplan.sim.routes.keep_out_of_walls`). Speeds are capped at
``v_pref`` (Helbing caps at 1.3 v_pref) so every human stays inside the
observation bounds.
"""

from __future__ import annotations

import numpy as np

from crowdplan.sim.obstacles import nearest_points, point_segment_distance

TAU_S = 0.5
V0 = 2.1
SIGMA_M = 0.3
U0 = 10.0
R_M = 0.2
BEHIND_WEIGHT = 0.5
OBSTACLE_RANGE_M = 3.0
SUBSTEPS = 5


def forces(
    pos: np.ndarray,
    vel: np.ndarray,
    pref_vel: np.ndarray,
    radius: np.ndarray,
    other_pos: np.ndarray,
    other_radius: np.ndarray,
    segments: np.ndarray,
) -> np.ndarray:
    """Accelerations ``(K, 2)`` of K social-force humans at ``pos`` among other agents and obstacle edges."""
    acc = (pref_vel - vel) / TAU_S
    if len(other_pos):
        diff = pos[:, None, :] - other_pos[None, :, :]  # from j to i
        dist = np.linalg.norm(diff, axis=-1)
        away = np.divide(diff, dist[..., None], out=np.zeros_like(diff), where=dist[..., None] > 1e-9)
        gap = dist - radius[:, None] - other_radius[None, :]
        magnitude = V0 / SIGMA_M * np.exp(-np.maximum(gap, 0.0) / SIGMA_M)
        speed = np.linalg.norm(pref_vel, axis=-1, keepdims=True)
        heading = np.divide(pref_vel, speed, out=np.zeros_like(pref_vel), where=speed > 1e-9)
        ahead = np.einsum("ki,kji->kj", heading, -away) >= 0.0  # j lies in i's walking direction
        weight = np.where(ahead, 1.0, BEHIND_WEIGHT)
        magnitude = np.where(dist > 1e-9, magnitude * weight, 0.0)  # an agent exerts no force on itself
        acc = acc + np.einsum("kj,kji->ki", magnitude, away)
    if len(segments):
        near = nearest_points(pos, segments)  # (K, M, 2)
        diff = pos[:, None, :] - near
        dist = np.linalg.norm(diff, axis=-1)
        away = np.divide(diff, dist[..., None], out=np.zeros_like(diff), where=dist[..., None] > 1e-9)
        magnitude = np.where(dist < OBSTACLE_RANGE_M, U0 / R_M * np.exp(-dist / R_M), 0.0)
        acc = acc + np.einsum("km,kmi->ki", magnitude, away)
    return acc


def step_velocities(
    pos: np.ndarray,
    vel: np.ndarray,
    pref_vel: np.ndarray,
    radius: np.ndarray,
    v_max: np.ndarray,
    others_pos: np.ndarray,
    others_vel: np.ndarray,
    others_radius: np.ndarray,
    segments: np.ndarray,
    dt: float,
) -> np.ndarray:
    """Velocities ``(K, 2)`` that carry each human to where the model takes it in one step of ``dt``.

    The model is integrated in ``SUBSTEPS`` explicit Euler sub-steps (0.05 s at
    dt = 0.25 s; one 0.25 s Euler step of a 0.5 s relaxation overshoots), with
    the other agents moving at their current velocities. The returned velocity
    is the step's mean, so the world's constant-velocity move ends where the
    sub-steps did.
    """
    h = dt / SUBSTEPS
    p, v = pos.copy(), vel.copy()
    if len(segments) and len(pos):  # only edges that can come within range this step exert a force
        reach = OBSTACLE_RANGE_M + float(np.max(v_max)) * dt
        segments = segments[point_segment_distance(pos, segments).min(axis=0) < reach]
    for s in range(SUBSTEPS):
        others = others_pos + others_vel * (s * h)
        every_pos = np.concatenate([p, others])
        every_radius = np.concatenate([radius, others_radius])
        v = v + h * forces(p, v, pref_vel, radius, every_pos, every_radius, segments)
        speed = np.linalg.norm(v, axis=-1)
        v = v * np.minimum(1.0, v_max / np.maximum(speed, 1e-12))[:, None]
        p = p + h * v
    return (p - pos) / dt
