"""The discrete action set: the single place that maps action indices to velocities.

Index 0 is "stop"; index ``1 + h * n_speeds + s`` is heading ``h * 2 pi / n_headings``
at speed number ``s`` (paper §IV.A: 16 headings x 5 speeds + stop = 81).

For a unicycle robot (``sim.kinematics = "unicycle"``) the headings are turns
relative to the robot's current heading, evenly spaced over ``+- sim.max_turn_rad``
(CrowdNav's rotation-limited set: 16 turns in [-pi/4, pi/4] x 5 speeds + stop).
"""

from __future__ import annotations

import numpy as np

from crowdplan.config import ActionConfig, SimConfig
from crowdplan.sim.geometry import rotate_vectors
from crowdplan.sim.world import ActionError


class ActionSet:
    """Velocities of the discrete actions, as fractions of v_pref.

    ``relative`` is true for a unicycle robot: the velocities are then in the robot's
    heading frame and :meth:`frame_angle` turns them into the world frame.
    """

    def __init__(self, cfg: ActionConfig | None = None, sim_cfg: SimConfig | None = None) -> None:
        cfg = cfg or ActionConfig()
        self.cfg = cfg
        turn = sim_cfg.turn_limit if sim_cfg is not None else None
        self.relative = turn is not None
        self.kinematics = "unicycle" if self.relative else "holonomic"
        i = np.arange(1, cfg.n_speeds + 1)
        if cfg.speed_spacing == "linear":
            speeds = i / cfg.n_speeds  # paper: i/5 v_pref
        else:
            speeds = (np.exp(i / cfg.n_speeds) - 1.0) / (np.e - 1.0)  # CrowdNav's exponential spacing
        if turn is not None:  # unicycle: turns relative to the heading
            headings = np.linspace(-turn, turn, cfg.n_headings) if cfg.n_headings > 1 else np.zeros(1)
        else:
            headings = np.arange(cfg.n_headings) * 2.0 * np.pi / cfg.n_headings
        self.speed_fractions = speeds
        self.headings = headings
        h, s = np.meshgrid(headings, speeds, indexing="ij")
        unit = np.stack([np.cos(h) * s, np.sin(h) * s], axis=-1).reshape(-1, 2)
        self._unit = np.concatenate([np.zeros((1, 2)), unit], axis=0)
        self._unit.flags.writeable = False

    @property
    def n(self) -> int:
        """Number of actions (81 by default)."""
        return self._unit.shape[0]

    @property
    def unit_velocities(self) -> np.ndarray:
        """Velocities for v_pref = 1, shape (n, 2)."""
        return self._unit

    def frame_angle(self, robot_theta: np.ndarray, other: np.ndarray | float = 0.0) -> np.ndarray:
        """Rotation from action frame to world: the heading for a unicycle, else ``other`` (a policy's frame)."""
        theta = np.asarray(robot_theta, dtype=float)
        return theta if self.relative else np.broadcast_to(np.asarray(other, dtype=float), theta.shape)

    def velocities(self, v_pref: float | np.ndarray = 1.0) -> np.ndarray:
        """All action velocities for a v_pref: (n, 2), or (B, n, 2) for an array of B."""
        v = np.asarray(v_pref, dtype=float)
        return self._unit * v[..., None, None] if v.ndim else self._unit * float(v)

    def to_velocity(self, index, v_pref: float | np.ndarray = 1.0) -> np.ndarray:
        """Velocity of action index (scalar or array of B), rejecting indices outside the set."""
        idx = np.asarray(index)
        if not np.issubdtype(idx.dtype, np.integer):
            if np.issubdtype(idx.dtype, np.floating) and np.all(np.isfinite(idx)) and np.all(idx == np.round(idx)):
                idx = idx.astype(np.int64)
            else:
                raise ActionError(f"action {index!r} is not an integer index into the {self.n}-action set")
        if np.any((idx < 0) | (idx >= self.n)):
            raise ActionError(f"action index {index!r} is outside the action set [0, {self.n - 1}]")
        return self._unit[idx] * np.asarray(v_pref, dtype=float)[..., None]

    def world_velocity(self, index, v_pref, angle) -> np.ndarray:
        """World-frame velocity (B, 2) of action indices whose frame is rotated by ``angle`` (B,)."""
        return rotate_vectors(self.to_velocity(index, v_pref), angle)

    def env_velocity(self, index, v_pref, robot_theta, frame: np.ndarray | float = 0.0) -> np.ndarray:
        """World-frame velocity (B, 2) that the env gives action indices (B,): turns from the heading for a unicycle.

        A holonomic robot's headings are world-frame, or turned by ``frame`` (B,): the goal
        direction of the robot-centric observation (``observation.action_frame``).
        """
        if self.relative:
            return self.world_velocity(index, v_pref, robot_theta)
        if isinstance(frame, float) and frame == 0.0:  # the world frame: no rotation on the hot path
            return self.to_velocity(index, v_pref)
        return self.world_velocity(index, v_pref, frame)

    def nearest(self, velocities: np.ndarray, v_pref: float | np.ndarray = 1.0) -> np.ndarray:
        """Index of the action closest to each velocity (..., 2): labels for imitating another policy."""
        v = np.asarray(velocities, dtype=float) / np.asarray(v_pref, dtype=float)[..., None]
        d = ((v[..., None, :] - self._unit) ** 2).sum(-1)
        return np.argmin(d, axis=-1)
