"""The step of a running one-slot :class:`~crowdplan.sim.world.CrowdWorld` on Python floats.

At B = 1 numpy's per-call overhead is most of a step's cost, so this performs the
batched path's arithmetic operation for operation on Python floats (IEEE doubles,
as in numpy; ``arctan2`` stays numpy's, whose SIMD kernel may round differently
from ``math.atan2``). Its episodes are bit-identical to the batched path's, which
tests/sim/test_determinism.py checks. It takes and returns plain numbers, so the
Gymnasium env (the hot path SB3 users pay for) need not build arrays only to
unpack them again.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from crowdplan.sim.humans import OrcaHumans

if TYPE_CHECKING:
    from crowdplan.sim.world import CrowdWorld

# A velocity may exceed v_pref by this relative amount (float32 ORCA output) before it is an error.
SPEED_TOLERANCE = 1e-4


class SlotEvents(NamedTuple):
    """:class:`~crowdplan.sim.state.StepEvents` of the one slot, as plain numbers."""

    min_separation_m: float
    collision: bool
    reached_goal: bool
    timeout: bool
    obstacle_gap_m: np.ndarray | None  # (1,) as in StepEvents; None without obstacles


def step_one_slot(world: CrowdWorld, vx: float, vy: float) -> SlotEvents:
    """Advance the running one-slot ``world`` by one step with robot velocity ``(vx, vy)``.

    The velocity is checked and clipped exactly as :meth:`CrowdWorld.check_velocities` does
    (a velocity that is not finite or too fast raises its :class:`~crowdplan.sim.world.ActionError`).
    """
    s, dt, n = world.state, world._dt, world.n_humans
    speed = math.sqrt(vx * vx + vy * vy)
    v_pref = float(s.robot_v_pref[0])
    if not speed <= v_pref:  # also NaN
        if speed <= v_pref * (1.0 + SPEED_TOLERANCE) + 1e-9:  # float excess: clip as the batched check does
            scale = v_pref / max(speed, 1e-12)
            vx, vy = vx * scale, vy * scale
            speed = math.sqrt(vx * vx + vy * vy)
        else:  # not finite or too fast: the batched check raises the error
            clipped, speeds = world._clip_velocities(np.array([[vx, vy]]), np.array([speed]))
            ((vx, vy),) = clipped.tolist()
            speed = float(speeds[0])
    vel = np.array([[vx, vy]])  # a fresh array, so the state never aliases the caller's
    if world._turn_limit is not None:
        world._check_turns(vel, world._turn_limit)
    ((rx, ry),) = s.robot_pos.tolist()
    ((gx, gy),) = s.robot_goal.tolist()
    robot_radius = float(s.robot_radius[0])
    human_pos = s.human_pos[0].tolist()
    human_radius = s.human_radius[0].tolist()

    # Humans choose velocities from the state at the start of the step.
    humans = world._humans
    if n == 0:
        human_vel = []
    elif isinstance(humans, OrcaHumans):
        pref = []
        goals, v_prefs = s.human_goal[0].tolist(), s.human_v_pref[0].tolist()
        for (px, py), (hgx, hgy), hv_pref in zip(human_pos, goals, v_prefs, strict=True):
            dx, dy = hgx - px, hgy - py  # geometry.preferred_velocity
            dist = math.sqrt(dx * dx + dy * dy)
            scale = (dist if dist < hv_pref else hv_pref) / dist if dist > 1e-9 else 0.0
            pref.append((dx * scale, dy * scale))
        human_vel = humans.step_slot(0, [rx, ry], s.robot_vel[0].tolist(), pref)
    else:
        human_vel = humans.velocities(s, ~world.done, True)[0].tolist()

    # Closest approach over the step (geometry.min_separation), then constant-velocity moves.
    dmin = math.inf
    new_pos: list[float] = []
    new_vel: list[float] = []
    for (px, py), (hvx, hvy), radius in zip(human_pos, human_vel, human_radius, strict=True):
        qx, qy = rx - px, ry - py
        wx, wy = vx - hvx, vy - hvy
        speed_sq = wx * wx + wy * wy
        t = 0.0
        if speed_sq > 0.0:
            t = -((qx * wx + qy * wy) / speed_sq)
            t = 0.0 if t < 0.0 else (dt if t > dt else t)  # clip to [0, dt]
        nx, ny = qx + wx * t, qy + wy * t
        gap = math.sqrt(nx * nx + ny * ny) - robot_radius - radius
        if gap < dmin and radius >= 0.0:  # a negative radius: absent from a replayed scene
            dmin = gap
        new_pos += (px + hvx * dt, py + hvy * dt)
        new_vel += (hvx, hvy)

    old_pos = s.robot_pos
    rx, ry = rx + vx * dt, ry + vy * dt
    # One array for the new positions and velocities (numpy's per-array cost dominates), viewed as the state's.
    new = np.array([rx, ry, *new_pos, *new_vel], dtype=np.float64)
    s.robot_pos = new[None, 0:2]
    s.robot_vel = vel
    s.robot_theta = np.arctan2(vel[:, 1], vel[:, 0]) if speed > 1e-9 else s.robot_theta.copy()
    s.human_pos = new[2 : 2 + 2 * n].reshape(1, n, 2)
    s.human_vel = new[2 + 2 * n :].reshape(1, n, 2)
    steps = int(world.steps[0]) + 1
    world.steps = np.array([steps])
    s.time_s = np.array([steps * dt])
    if world._scene is not None:
        world._scene.apply_presence(s, [0], world.steps)

    dx, dy = rx - gx, ry - gy
    collision = dmin < 0.0
    wall_gap = None
    if s.obstacle_mask.shape[1]:
        wall_gap = world._obstacle_gaps(old_pos, np.array([True]))
        collision = collision or bool(wall_gap[0] < 0.0)
    reached = not collision and math.sqrt(dx * dx + dy * dy) < robot_radius
    timeout = not (collision or reached) and steps >= world._max_steps
    world.done = np.array([collision or reached or timeout])
    return SlotEvents(dmin, collision, reached, timeout, wall_gap)
