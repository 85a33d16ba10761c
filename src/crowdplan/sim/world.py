"""The batched world: B independent episodes stepped at once.

A step is a fixed sequence: humans choose velocities from the state at the
start of the step, every agent moves at constant velocity for one time step,
then events are detected over the whole step (closest approach, so nothing
tunnels). Rewards are not computed here: see :mod:`crowdplan.envs.rewards`.
"""

from __future__ import annotations

import numpy as np

from crowdplan.errors import CrowdplanError

from crowdplan.config import OrcaConfig, SimConfig
from crowdplan.sim.geometry import min_separation
from crowdplan.sim.humans import make_humans
from crowdplan.sim.state import CrowdState, EpisodeSpec, StepEvents

# A velocity may exceed v_pref by this relative amount (float32 ORCA output) before it is an error.
SPEED_TOLERANCE = 1e-4


class ActionError(CrowdplanError):
    """An action outside the action space."""


class CrowdWorld:
    """B crowd-navigation episodes with one robot and N humans each.

    Args:
        sim_cfg: world settings.
        orca_cfg: ORCA settings for the humans.
        batch_size: number of independent episodes B.
    """

    def __init__(self, sim_cfg: SimConfig, orca_cfg: OrcaConfig | None = None, batch_size: int = 1) -> None:
        if batch_size < 1:
            raise ValueError("batch_size must be at least 1")
        self.sim_cfg = sim_cfg
        self.orca_cfg = orca_cfg or OrcaConfig()
        self.batch_size = batch_size
        self.n_humans = sim_cfg.n_humans
        self.state = CrowdState.empty(batch_size, sim_cfg.n_humans)
        self.done = np.ones(batch_size, dtype=bool)  # a slot is done until reset
        self._humans = make_humans(sim_cfg, self.orca_cfg, batch_size)
        self._dt = sim_cfg.time_step_s
        # Steps, not float time, decide the time limit: 25 s / 0.25 s = exactly 100 steps.
        self.steps = np.zeros(batch_size, dtype=np.int64)
        self._max_steps = sim_cfg.max_steps

    def reset(self, slot: int, spec: EpisodeSpec) -> None:
        """Start a new episode in one slot."""
        if spec.n_humans != self.n_humans:
            raise ValueError(f"episode has {spec.n_humans} humans but the world was built for {self.n_humans}")
        self.state.load(slot, spec)
        self.steps[slot] = 0
        self.done[slot] = False
        self._humans.reset(slot, self.state)

    def check_velocities(self, robot_vel: np.ndarray) -> np.ndarray:
        """Validate robot velocities (B, 2): finite and no faster than v_pref."""
        robot_vel = np.asarray(robot_vel, dtype=np.float64)
        if robot_vel.shape != (self.batch_size, 2):
            raise ActionError(f"robot velocities must have shape ({self.batch_size}, 2), got {robot_vel.shape}")
        if not np.all(np.isfinite(robot_vel)):
            raise ActionError("robot velocity contains NaN or infinity; policies must output finite velocities")
        speed = np.linalg.norm(robot_vel, axis=1)
        limit = self.state.robot_v_pref * (1.0 + SPEED_TOLERANCE) + 1e-9
        too_fast = speed > limit
        if np.any(too_fast & ~self.done):
            b = int(np.flatnonzero(too_fast & ~self.done)[0])
            raise ActionError(
                f"robot speed {speed[b]:.4f} m/s exceeds v_pref {self.state.robot_v_pref[b]:.4f} m/s; "
                "scale the velocity down or use the discrete action set"
            )
        # Clip the tolerated float excess so v_pref is a hard limit.
        scale = np.where(speed > self.state.robot_v_pref, self.state.robot_v_pref / np.maximum(speed, 1e-12), 1.0)
        return robot_vel * scale[:, None]

    def step(self, robot_vel: np.ndarray) -> StepEvents:
        """Advance every running slot by one time step with the given robot velocities.

        Finished slots are left untouched (their events are all false) until reset.
        """
        robot_vel = self.check_velocities(robot_vel)
        s, dt, active = self.state, self._dt, ~self.done
        human_vel = self._humans.velocities(s, active)

        if self.n_humans:
            gaps = min_separation(s.robot_pos, robot_vel, s.robot_radius, s.human_pos, human_vel, s.human_radius, dt)
            dmin = gaps.min(axis=1)
        else:
            dmin = np.full(self.batch_size, np.inf)

        act = active[:, None]
        s.robot_pos = np.where(act, s.robot_pos + robot_vel * dt, s.robot_pos)
        s.robot_vel = np.where(act, robot_vel, s.robot_vel)
        moving = np.linalg.norm(robot_vel, axis=1) > 1e-9
        s.robot_theta = np.where(active & moving, np.arctan2(robot_vel[:, 1], robot_vel[:, 0]), s.robot_theta)
        s.human_pos = np.where(act[..., None], s.human_pos + human_vel * dt, s.human_pos)
        s.human_vel = human_vel
        self.steps = self.steps + active
        s.time_s = self.steps * dt

        collision = active & (dmin < 0.0)
        to_goal = np.linalg.norm(s.robot_pos - s.robot_goal, axis=1)
        reached = active & ~collision & (to_goal < s.robot_radius)
        timeout = active & ~collision & ~reached & (self.steps >= self._max_steps)
        self.done = self.done | collision | reached | timeout
        return StepEvents(
            min_separation_m=np.where(active, dmin, np.inf),
            collision=collision,
            reached_goal=reached,
            timeout=timeout,
        )
