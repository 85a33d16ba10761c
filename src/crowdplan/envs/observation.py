"""Observation spaces and encoders shared by the single and the vector env.

``"flat"`` is the paper's joint state (§II): the robot's full state followed by
every human's observable state, 9 + 5 N floats, in the world frame. ``"structured"``
keeps the parts apart for policies that treat humans as a set (attention,
pooling); its mask marks the rows that are real humans, which is every row while
the crowd size is fixed, so a padded batch can share the same layout.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from crowdplan import types as T
from crowdplan.config import SimConfig
from crowdplan.errors import CrowdplanError
from crowdplan.sim import CrowdState

FLAT, STRUCTURED = "flat", "structured"
OBSERVATIONS = (FLAT, STRUCTURED)


def _bounds(cfg: SimConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Finite bounds that every reachable state satisfies (Gymnasium warns on infinite ones).

    Nobody starts farther out than the scene's corner and nobody outruns v_pref,
    so positions stay within that distance plus v_pref times the time limit.
    """
    start = max(cfg.circle_radius_m + cfg.position_noise_m * np.sqrt(2.0), cfg.square_width_m / np.sqrt(2.0))
    speed = max(cfg.robot_v_pref, cfg.human_v_pref) * 1.01  # ORCA's float32 output may exceed v_pref slightly
    dist = start + speed * cfg.time_limit_s + 1.0
    radius = max(cfg.robot_radius_m, 0.5 if cfg.randomize_human_radius else cfg.human_radius_m)
    r_high = np.empty(T.ROBOT_DIM, dtype=np.float32)
    r_high[[T.R_PX, T.R_PY, T.R_GX, T.R_GY]] = dist
    r_high[[T.R_VX, T.R_VY]] = speed
    r_high[[T.R_RADIUS, T.R_VPREF, T.R_THETA]] = radius, cfg.robot_v_pref, np.pi
    r_low = -r_high
    r_low[[T.R_RADIUS, T.R_VPREF]] = 0.0
    h_high = np.empty(T.HUMAN_DIM, dtype=np.float32)
    h_high[[T.H_PX, T.H_PY]] = dist
    h_high[[T.H_VX, T.H_VY]] = speed
    h_high[T.H_RADIUS] = radius
    h_low = -h_high
    h_low[T.H_RADIUS] = 0.0
    return r_low, r_high, h_low, h_high


def check_observation_kind(kind: str) -> str:
    if kind not in OBSERVATIONS:
        raise CrowdplanError(f"unknown observation {kind!r}; use one of {', '.join(OBSERVATIONS)}")
    return kind


def observation_space(kind: str, cfg: SimConfig) -> spaces.Space:
    """The single-episode observation space of ``kind`` for the world ``cfg`` (float32)."""
    r_low, r_high, h_low, h_high = _bounds(cfg)
    n_humans = cfg.n_humans
    if check_observation_kind(kind) == FLAT:
        low = np.concatenate([r_low, np.tile(h_low, n_humans)])
        high = np.concatenate([r_high, np.tile(h_high, n_humans)])
        return spaces.Box(low, high, dtype=np.float32)
    return spaces.Dict(
        {
            "robot": spaces.Box(r_low, r_high, dtype=np.float32),
            "humans": spaces.Box(np.tile(h_low, (n_humans, 1)), np.tile(h_high, (n_humans, 1)), dtype=np.float32),
            "mask": spaces.Box(0.0, 1.0, (n_humans,), dtype=np.float32),
        }
    )


def encode(state: CrowdState, kind: str) -> np.ndarray | dict[str, np.ndarray]:
    """Observations of all B episodes: (B, 9 + 5N) for flat, a dict of (B, ...) arrays for structured."""
    return encode_arrays(state.robot_full(), state.humans_observable(), kind)


def encode_arrays(robot: np.ndarray, humans: np.ndarray, kind: str) -> np.ndarray | dict[str, np.ndarray]:
    """:func:`encode` from robot full states (B, 9) and human observable states (B, N, 5).

    A policy that was trained on the env sees the same numbers through this at evaluation.
    """
    robot = np.asarray(robot, dtype=np.float32)
    humans = np.asarray(humans, dtype=np.float32)
    if kind == FLAT:
        return np.concatenate([robot, humans.reshape(humans.shape[0], -1)], axis=1)
    return {"robot": robot, "humans": humans, "mask": np.ones(humans.shape[:2], dtype=np.float32)}


def select(obs: np.ndarray | dict[str, np.ndarray], row: int) -> np.ndarray | dict[str, np.ndarray]:
    """One episode's observation out of a batched one."""
    if isinstance(obs, dict):
        return {k: v[row] for k, v in obs.items()}
    return obs[row]
