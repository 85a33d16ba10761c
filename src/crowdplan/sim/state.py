"""Plain containers for episode set-ups, batched world state and step events."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from crowdplan import types as T
from crowdplan.sim.obstacles import nearest_points, point_segment_distance, segments_of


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
    # Issue 17; the defaults are the paper's open world (see docs/world.md).
    obstacles: tuple[np.ndarray, ...] = ()  # static obstacles, each (V, 2): V = 2 a segment, V >= 3 a polygon
    human_model: np.ndarray | None = None  # (N,) indices into config.world.HUMAN_MODELS; None: sim.human_policy
    human_waypoints: tuple[np.ndarray, ...] = ()  # per human (K, 2) route around obstacles, ending at its goal
    human_tracks: tuple[np.ndarray, ...] = ()  # per human (T, 2) replayed positions every time step ((0, 2): none)
    human_group: np.ndarray | None = field(default=None)  # (N,) group id per human (equal ids walk together)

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
    # Static obstacle edges of each slot, padded to the batch's largest count; mask marks the real ones.
    obstacle_segments: np.ndarray = field(default_factory=lambda: np.zeros((1, 0, 2, 2)))  # (B, M, 2, 2)
    obstacle_mask: np.ndarray = field(default_factory=lambda: np.zeros((1, 0), dtype=bool))  # (B, M)

    @classmethod
    def empty(cls, batch_size: int, n_humans: int) -> CrowdState:
        b, n = batch_size, n_humans
        return cls(
            obstacle_segments=np.zeros((b, 0, 2, 2)),
            obstacle_mask=np.zeros((b, 0), dtype=bool),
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
        if spec.obstacles or self.obstacle_mask.shape[1]:
            self._load_obstacles(slot, segments_of(spec.obstacles))

    def _load_obstacles(self, slot: int, segs: np.ndarray) -> None:
        m = len(segs)
        if m > self.obstacle_mask.shape[1]:  # grow the padding for the whole batch
            b, extra = self.obstacle_mask.shape[0], m - self.obstacle_mask.shape[1]
            self.obstacle_segments = np.concatenate([self.obstacle_segments, np.zeros((b, extra, 2, 2))], axis=1)
            self.obstacle_mask = np.concatenate([self.obstacle_mask, np.zeros((b, extra), dtype=bool)], axis=1)
        self.obstacle_segments[slot] = 0.0
        self.obstacle_segments[slot, :m] = segs
        self.obstacle_mask[slot] = False
        self.obstacle_mask[slot, :m] = True

    def slot_segments(self, slot: int) -> np.ndarray:
        """The real obstacle edges ``(M, 2, 2)`` of one slot."""
        return self.obstacle_segments[slot][self.obstacle_mask[slot]]

    def obstacle_entities(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The robot's ``k`` nearest obstacle edges as static entities ``(B, k, 5)`` and their mask ``(B, k)``.

        Each edge is its point nearest the robot, in the human layout with zero
        velocity and radius (an attention encoder reads it like a standing human
        of no size); rows past a slot's edge count are zero with mask 0.
        """
        b = self.robot_pos.shape[0]
        out = np.zeros((b, k, T.HUMAN_DIM))
        mask = np.zeros((b, k))
        for slot in range(b):
            segs = self.slot_segments(slot)
            if not len(segs) or not k:
                continue
            d = point_segment_distance(self.robot_pos[slot], segs)
            order = np.argsort(d, kind="stable")[:k]
            out[slot, : len(order), T.H_PX : T.H_PY + 1] = nearest_points(self.robot_pos[slot], segs)[order]
            mask[slot, : len(order)] = 1.0
        return out, mask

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
    obstacle_gap_m: np.ndarray | None = None  # (B,) robot's smallest gap to an obstacle over the step; None: none
