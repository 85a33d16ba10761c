"""The batched world: B independent episodes stepped at once.

A step is a fixed sequence: humans choose velocities from the state at the
start of the step, every agent moves at constant velocity for one time step,
then events are detected over the whole step (closest approach, so nothing
tunnels). Rewards are not computed here: see :mod:`crowdplan.envs.rewards`.

A one-slot world (the Gymnasium env's) takes a plain-Python path through the
same arithmetic, because numpy's per-call overhead dominates at B = 1; both
paths give bit-identical episodes (tests/sim/test_determinism.py).
"""

from __future__ import annotations

import math
from itertools import chain

import numpy as np

from crowdplan.config import OrcaConfig, SimConfig, WorldConfig
from crowdplan.errors import CrowdplanError
from crowdplan.sim.crowd import MixedHumans
from crowdplan.sim.geometry import min_separation
from crowdplan.sim.humans import OrcaHumans, make_humans
from crowdplan.sim.kinematics import turn_violation
from crowdplan.sim.obstacles import sweep_distance
from crowdplan.sim.state import CrowdState, EpisodeSpec, StepEvents

# A velocity may exceed v_pref by this relative amount (float32 ORCA output) before it is an error.
SPEED_TOLERANCE = 1e-4

_add_reduce = np.add.reduce
_sqrt = np.sqrt


class ActionError(CrowdplanError):
    """An action outside the action space."""


class CrowdWorld:
    """B crowd-navigation episodes with one robot and N humans each.

    Args:
        sim_cfg: world settings.
        orca_cfg: ORCA settings for the humans.
        batch_size: number of independent episodes B.
        world_cfg: obstacles and human models; None or the default is the paper's world.
    """

    def __init__(
        self,
        sim_cfg: SimConfig,
        orca_cfg: OrcaConfig | None = None,
        batch_size: int = 1,
        world_cfg: WorldConfig | None = None,
    ) -> None:
        if batch_size < 1:
            raise ValueError("batch_size must be at least 1")
        self.sim_cfg = sim_cfg
        self.orca_cfg = orca_cfg or OrcaConfig()
        self.batch_size = batch_size
        self.n_humans = sim_cfg.n_humans
        self.state = CrowdState.empty(batch_size, sim_cfg.n_humans)
        self.done = np.ones(batch_size, dtype=bool)  # a slot is done until reset
        if world_cfg is None or world_cfg.is_default:
            self._humans = make_humans(sim_cfg, self.orca_cfg, batch_size)
        else:
            self._humans = MixedHumans(sim_cfg, self.orca_cfg, batch_size)
        self._dt = sim_cfg.time_step_s
        # Steps, not float time, decide the time limit: 25 s / 0.25 s = exactly 100 steps.
        self.steps = np.zeros(batch_size, dtype=np.int64)
        self._max_steps = sim_cfg.max_steps
        self._turn_limit = sim_cfg.turn_limit  # None: holonomic

    def reset(self, slot: int, spec: EpisodeSpec) -> None:
        """Start a new episode in one slot."""
        if spec.n_humans != self.n_humans:
            raise ValueError(f"episode has {spec.n_humans} humans but the world was built for {self.n_humans}")
        self.state.load(slot, spec)
        self.steps[slot] = 0
        self.done[slot] = False
        if isinstance(self._humans, MixedHumans):
            self._humans.reset(slot, self.state, spec)
        elif spec.obstacles or spec.human_model is not None:
            raise ValueError("this episode has obstacles or human models; build the world with its world_cfg")
        else:
            self._humans.reset(slot, self.state)

    def _obstacle_gaps(self, old_pos: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Per slot, the robot's smallest surface gap (B,) to an obstacle edge over the step (inf: none)."""
        s = self.state
        gaps = np.full(self.batch_size, np.inf)
        for b in np.flatnonzero(active & s.obstacle_mask.any(axis=1)).tolist():
            d = sweep_distance(old_pos[b], s.robot_pos[b], s.slot_segments(b))
            gaps[b] = float(d.min()) - float(s.robot_radius[b])
        return gaps

    def check_velocities(self, robot_vel: np.ndarray) -> np.ndarray:
        """Validate robot velocities (B, 2): finite and no faster than v_pref; returns a clipped copy."""
        return self._checked_velocities(robot_vel)[0]

    def _as_velocity_array(self, robot_vel: np.ndarray) -> np.ndarray:
        vel = np.array(robot_vel, dtype=np.float64)  # a fresh array, so the state never aliases the caller's
        if vel.shape != (self.batch_size, 2):
            raise ActionError(f"robot velocities must have shape ({self.batch_size}, 2), got {vel.shape}")
        return vel

    def _checked_velocities(self, robot_vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Checked velocities (a fresh array) and their speeds."""
        vel = self._as_velocity_array(robot_vel)
        speed = _sqrt(_add_reduce(vel * vel, axis=1))
        if not (speed <= self.state.robot_v_pref).all():  # usually finite and within v_pref: nothing to clip
            vel, speed = self._clip_velocities(vel, speed)
        if self._turn_limit is not None:
            self._check_turns(vel)
        return vel, speed

    def _check_turns(self, vel: np.ndarray) -> None:
        """A unicycle robot cannot be asked to turn faster than its limit."""
        excess = np.where(self.done, 0.0, turn_violation(vel, self.state.robot_theta, self._turn_limit))
        if np.any(excess > 0):
            b = int(np.flatnonzero(excess > 0)[0])
            raise ActionError(
                f"the unicycle robot can turn at most {self._turn_limit:.3f} rad a step, but the velocity asks "
                f"for {self._turn_limit + excess[b]:.3f} rad; use the rotation-limited action set "
                "(ActionSet with sim.kinematics=unicycle) or sim.kinematics.limit_turn"
            )

    def _clip_velocities(self, vel: np.ndarray, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reject non-finite or too fast velocities; clip the tolerated float excess so v_pref is a hard limit."""
        v_pref = self.state.robot_v_pref
        if not np.all(np.isfinite(vel)):
            raise ActionError("robot velocity contains NaN or infinity; policies must output finite velocities")
        limit = v_pref * (1.0 + SPEED_TOLERANCE) + 1e-9
        too_fast = (speed > limit) & ~self.done
        if np.any(too_fast):
            b = int(np.flatnonzero(too_fast)[0])
            raise ActionError(
                f"robot speed {speed[b]:.4f} m/s exceeds v_pref {v_pref[b]:.4f} m/s; "
                "scale the velocity down or use the discrete action set"
            )
        scale = np.where(speed > v_pref, v_pref / np.maximum(speed, 1e-12), 1.0)
        vel = vel * scale[:, None]
        return vel, _sqrt(_add_reduce(vel * vel, axis=1))

    def step(self, robot_vel: np.ndarray) -> StepEvents:
        """Advance every running slot by one time step with the given robot velocities.

        Finished slots are left untouched (their events are all false) until reset.
        """
        if self.batch_size == 1 and not self.done[0]:
            return self._step_one(robot_vel)
        robot_vel, speed = self._checked_velocities(robot_vel)
        s, dt, done = self.state, self._dt, self.done
        # Every slot running is the common case; it skips the masking (same numbers either way).
        all_active = not done.any()
        active = ~done
        human_vel = self._humans.velocities(s, active, all_active)

        if self.n_humans:
            gaps = min_separation(s.robot_pos, robot_vel, s.robot_radius, s.human_pos, human_vel, s.human_radius, dt)
            dmin = gaps.min(axis=1)
        else:
            dmin = np.full(self.batch_size, np.inf)

        heading = np.arctan2(robot_vel[:, 1], robot_vel[:, 0])
        moving = speed > 1e-9
        old_pos = s.robot_pos
        if all_active:
            s.robot_pos = s.robot_pos + robot_vel * dt
            s.robot_vel = robot_vel
            s.robot_theta = np.where(moving, heading, s.robot_theta)
            s.human_pos = s.human_pos + human_vel * dt
            self.steps = self.steps + 1
        else:
            act = active[:, None]
            s.robot_pos = np.where(act, s.robot_pos + robot_vel * dt, s.robot_pos)
            s.robot_vel = np.where(act, robot_vel, s.robot_vel)
            s.robot_theta = np.where(active & moving, heading, s.robot_theta)
            s.human_pos = np.where(act[..., None], s.human_pos + human_vel * dt, s.human_pos)
            self.steps = self.steps + active
        s.human_vel = human_vel
        s.time_s = self.steps * dt

        to_goal = s.robot_pos - s.robot_goal
        to_goal = _sqrt(_add_reduce(to_goal * to_goal, axis=1))
        collision = dmin < 0.0
        wall_gap = None
        if s.obstacle_mask.shape[1]:
            wall_gap = self._obstacle_gaps(old_pos, active)
            collision = collision | (wall_gap < 0.0)
        reached = (to_goal < s.robot_radius) & ~collision
        timeout = (self.steps >= self._max_steps) & ~(collision | reached)
        if not all_active:
            collision &= active
            reached &= active
            timeout &= active
            dmin = np.where(active, dmin, np.inf)
        self.done = done | collision | reached | timeout
        return StepEvents(
            min_separation_m=dmin, collision=collision, reached_goal=reached, timeout=timeout, obstacle_gap_m=wall_gap
        )

    def _step_one(self, robot_vel: np.ndarray) -> StepEvents:
        """:meth:`step` for a running one-slot world (the Gymnasium env's), on Python floats.

        At B = 1 numpy's per-call overhead is most of the cost, so this performs the
        batched path's arithmetic operation for operation on Python floats (IEEE
        doubles, as in numpy; ``arctan2`` stays numpy's). Its episodes are
        bit-identical to the batched path's, which the tests check.
        """
        s, dt, n = self.state, self._dt, self.n_humans
        vel = self._as_velocity_array(robot_vel)
        ((vx, vy),) = vel.tolist()
        speed = math.sqrt(vx * vx + vy * vy)
        v_pref = float(s.robot_v_pref[0])
        if not speed <= v_pref:  # also NaN
            if speed <= v_pref * (1.0 + SPEED_TOLERANCE) + 1e-9:  # float excess: clip as _clip_velocities does
                scale = v_pref / max(speed, 1e-12)
                vx, vy = vx * scale, vy * scale
                vel = np.array([[vx, vy]])
                speed = math.sqrt(vx * vx + vy * vy)
            else:  # not finite or too fast: the batched check raises the error
                vel, speeds = self._clip_velocities(vel, np.array([speed]))
                ((vx, vy),) = vel.tolist()
                speed = float(speeds[0])
        if self._turn_limit is not None:
            self._check_turns(vel)
        ((rx, ry),) = s.robot_pos.tolist()
        ((gx, gy),) = s.robot_goal.tolist()
        robot_radius = float(s.robot_radius[0])
        human_pos = s.human_pos[0].tolist()
        human_radius = s.human_radius[0].tolist()

        # Humans choose velocities from the state at the start of the step.
        if n == 0:
            human_vel = []
        elif isinstance(self._humans, OrcaHumans):
            pref = []
            goals, v_prefs = s.human_goal[0].tolist(), s.human_v_pref[0].tolist()
            for (px, py), (hgx, hgy), v_pref in zip(human_pos, goals, v_prefs, strict=True):
                dx, dy = hgx - px, hgy - py  # geometry.preferred_velocity
                dist = math.sqrt(dx * dx + dy * dy)
                scale = (dist if dist < v_pref else v_pref) / dist if dist > 1e-9 else 0.0
                pref.append((dx * scale, dy * scale))
            human_vel = self._humans.step_slot(0, [rx, ry], s.robot_vel[0].tolist(), pref)
        else:
            human_vel = self._humans.velocities(s, ~self.done, True)[0].tolist()

        # Closest approach over the step (geometry.min_separation), then constant-velocity moves.
        dmin = math.inf
        new_pos = []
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
            if gap < dmin:
                dmin = gap
            new_pos += (px + hvx * dt, py + hvy * dt)  # flat: numpy builds arrays fastest from flat lists

        old_pos = s.robot_pos
        rx, ry = rx + vx * dt, ry + vy * dt
        s.robot_pos = np.array([[rx, ry]])
        s.robot_vel = vel
        s.robot_theta = np.arctan2(vel[:, 1], vel[:, 0]) if speed > 1e-9 else s.robot_theta.copy()
        s.human_pos = np.array(new_pos, dtype=np.float64).reshape(1, n, 2)
        s.human_vel = np.fromiter(chain.from_iterable(human_vel), np.float64, 2 * n).reshape(1, n, 2)
        self.steps = self.steps + 1
        s.time_s = self.steps * dt

        dx, dy = rx - gx, ry - gy
        collision = dmin < 0.0
        wall_gap = None
        if s.obstacle_mask.shape[1]:
            wall_gap = self._obstacle_gaps(old_pos, np.array([True]))
            collision = collision or bool(wall_gap[0] < 0.0)
        reached = not collision and math.sqrt(dx * dx + dy * dy) < robot_radius
        timeout = not (collision or reached) and int(self.steps[0]) >= self._max_steps
        self.done = np.array([collision or reached or timeout])
        return StepEvents(
            min_separation_m=np.array([dmin]),
            collision=np.array([collision]),
            reached_goal=np.array([reached]),
            timeout=np.array([timeout]),
            obstacle_gap_m=wall_gap,
        )
