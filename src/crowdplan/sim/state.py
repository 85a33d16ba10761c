"""Plain containers for episode set-ups, batched world state and step events."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crowdplan import types as T


@dataclass
class EpisodeSpec:
    """Initial state of one episode, as drawn by a scenario.

    Units are metres, seconds and radians. Human arrays have a leading axis of
    length N (possibly 0).
    """

    robot_pos: np.ndarray  # (2,)
    robot_goal: np.ndarray  # (2,)
    robot_radius_m: float
    robot_v_pref: float
    robot_theta: float
    human_pos: np.ndarray  # (N, 2)
    human_goal: np.ndarray  # (N, 2)
    human_radius_m: np.ndarray  # (N,)
    human_v_pref: np.ndarray  # (N,)

    @property
    def n_humans(self) -> int:
        return int(self.human_pos.shape[0])


@dataclass
class CrowdState:
    """The state of B independent episodes, as arrays over the batch."""

    robot_pos: np.ndarray  # (B, 2)
    robot_vel: np.ndarray  # (B, 2)
    robot_radius: np.ndarray  # (B,)
    robot_goal: np.ndarray  # (B, 2)
    robot_v_pref: np.ndarray  # (B,)
    robot_theta: np.ndarray  # (B,)
    human_pos: np.ndarray  # (B, N, 2)
    human_vel: np.ndarray  # (B, N, 2)
    human_radius: np.ndarray  # (B, N)
    human_goal: np.ndarray  # (B, N, 2)
    human_v_pref: np.ndarray  # (B, N)
    time_s: np.ndarray  # (B,)

    @classmethod
    def empty(cls, batch_size: int, n_humans: int) -> CrowdState:
        b, n = batch_size, n_humans
        return cls(
            robot_pos=np.zeros((b, 2)),
            robot_vel=np.zeros((b, 2)),
            robot_radius=np.zeros(b),
            robot_goal=np.zeros((b, 2)),
            robot_v_pref=np.zeros(b),
            robot_theta=np.zeros(b),
            human_pos=np.zeros((b, n, 2)),
            human_vel=np.zeros((b, n, 2)),
            human_radius=np.zeros((b, n)),
            human_goal=np.zeros((b, n, 2)),
            human_v_pref=np.zeros((b, n)),
            time_s=np.zeros(b),
        )

    def load(self, slot: int, spec: EpisodeSpec) -> None:
        """Write an episode's initial state into one slot of the batch."""
        self.robot_pos[slot] = spec.robot_pos
        self.robot_vel[slot] = 0.0
        self.robot_radius[slot] = spec.robot_radius_m
        self.robot_goal[slot] = spec.robot_goal
        self.robot_v_pref[slot] = spec.robot_v_pref
        self.robot_theta[slot] = spec.robot_theta
        self.human_pos[slot] = spec.human_pos
        self.human_vel[slot] = 0.0
        self.human_radius[slot] = spec.human_radius_m
        self.human_goal[slot] = spec.human_goal
        self.human_v_pref[slot] = spec.human_v_pref
        self.time_s[slot] = 0.0

    def robot_full(self) -> np.ndarray:
        """Robot full state ``(B, 9)`` in the layout of :data:`crowdplan.types.ROBOT_FIELDS`."""
        out = np.empty((self.robot_pos.shape[0], T.ROBOT_DIM))
        out[:, T.R_PX : T.R_PY + 1] = self.robot_pos
        out[:, T.R_VX : T.R_VY + 1] = self.robot_vel
        out[:, T.R_RADIUS] = self.robot_radius
        out[:, T.R_GX : T.R_GY + 1] = self.robot_goal
        out[:, T.R_VPREF] = self.robot_v_pref
        out[:, T.R_THETA] = self.robot_theta
        return out

    def humans_observable(self) -> np.ndarray:
        """Human observable states ``(B, N, 5)`` in the layout of :data:`crowdplan.types.HUMAN_FIELDS`."""
        b, n = self.human_radius.shape
        out = np.empty((b, n, T.HUMAN_DIM))
        out[..., T.H_PX : T.H_PY + 1] = self.human_pos
        out[..., T.H_VX : T.H_VY + 1] = self.human_vel
        out[..., T.H_RADIUS] = self.human_radius
        return out

    def copy(self) -> CrowdState:
        return CrowdState(**{k: v.copy() for k, v in self.__dict__.items()})


@dataclass
class StepEvents:
    """What happened in one step of each episode of the batch."""

    min_separation_m: np.ndarray  # (B,) smallest surface gap to any human over the step (inf: none)
    collision: np.ndarray  # (B,) bool
    reached_goal: np.ndarray  # (B,) bool
    timeout: np.ndarray  # (B,) bool, time limit reached without collision or goal
