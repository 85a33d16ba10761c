"""The batched world: B independent episodes stepped at once.

A step is a fixed sequence: humans choose velocities from the state at the
start of the step, every agent moves at constant velocity for one time step,
then events are detected over the whole step (closest approach, so nothing
tunnels). Rewards are not computed here: see :mod:`crowdplan.envs.rewards`.

A one-slot world (the Gymnasium env's) takes a plain-Python path through the
same arithmetic (:mod:`crowdplan.sim.one_slot`), because numpy's per-call overhead
dominates at B = 1; both paths give bit-identical episodes (tests/sim/test_determinism.py).
"""

from __future__ import annotations

import numpy as np

from crowdplan.config import OrcaConfig, SimConfig, WorldConfig
from crowdplan.errors import CrowdplanError
from crowdplan.sim.crowd import MixedHumans
from crowdplan.sim.geometry import min_separation
from crowdplan.sim.humans import ConstantVelocityHumans, OrcaHumans, make_humans
from crowdplan.sim.kinematics import turn_violation
from crowdplan.sim.obstacles import sweep_distance
from crowdplan.sim.one_slot import SPEED_TOLERANCE, step_one_slot
from crowdplan.sim.state import CrowdState, EpisodeSpec, StepEvents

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
        self._humans: OrcaHumans | ConstantVelocityHumans | MixedHumans
        if world_cfg is None or world_cfg.is_default:
            self._humans = make_humans(sim_cfg, self.orca_cfg, batch_size)
        else:
            self._humans = MixedHumans(sim_cfg, self.orca_cfg, batch_size)
        self._dt = sim_cfg.time_step_s
        # Steps, not float time, decide the time limit: 25 s / 0.25 s = exactly 100 steps.
        self.steps = np.zeros(batch_size, dtype=np.int64)
        self._max_steps = sim_cfg.max_steps
        self._turn_limit = sim_cfg.turn_limit  # None: holonomic
        # A replayed scene: pedestrians come and leave, an absent one has radius ABSENT_RADIUS and meets no one.
        scene = world_cfg is not None and world_cfg.tracks_mode == "scene"
        self._scene = self._humans if scene and isinstance(self._humans, MixedHumans) else None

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
        if self._scene is not None:
            self._scene.apply_presence(self.state, [slot], self.steps)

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
            self._check_turns(vel, self._turn_limit)
        return vel, speed

    def _check_turns(self, vel: np.ndarray, limit: float) -> None:
        """A unicycle robot cannot be asked to turn faster than its limit."""
        excess = np.where(self.done, 0.0, turn_violation(vel, self.state.robot_theta, limit))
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
            if self._scene is not None:
                gaps = np.where(s.human_radius >= 0, gaps, np.inf)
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
        if self._scene is not None:
            self._scene.apply_presence(s, np.flatnonzero(active).tolist(), self.steps)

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
        """:meth:`step` for a running one-slot world (the Gymnasium env's), on Python floats."""
        ((vx, vy),) = self._as_velocity_array(robot_vel).tolist()
        e = step_one_slot(self, vx, vy)
        return StepEvents(
            min_separation_m=np.array([e.min_separation_m]),
            collision=np.array([e.collision]),
            reached_goal=np.array([e.reached_goal]),
            timeout=np.array([e.timeout]),
            obstacle_gap_m=e.obstacle_gap_m,
        )
