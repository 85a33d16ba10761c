"""Observation spaces and encoders shared by the single and the vector env.

``"flat"`` is the paper's joint state (§II): the robot's full state followed by
every human's observable state, 9 + 5 N floats, in the world frame. ``"structured"``
keeps the parts apart for policies that treat humans as a set (attention,
pooling); its mask marks the rows that are real humans, which is every row while
the crowd size is fixed, so a padded batch can share the same layout.

In a scene with static obstacles (``[world]``, issue 17) the structured
observation also holds ``"obstacles"``: the robot's ``world.observed_obstacles``
nearest obstacle edges, each as its point nearest the robot in the human layout
with zero velocity and radius, so an encoder that reads humans as a set can read
them as standing entities; ``"obstacle_mask"`` marks the real rows. The flat
joint state is the paper's and stays without them (docs/world.md).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from crowdplan import types as T
from crowdplan.config import SimConfig, WorldConfig
from crowdplan.errors import CrowdplanError
from crowdplan.sim import CrowdState

FLAT, STRUCTURED = "flat", "structured"
OBSERVATIONS = (FLAT, STRUCTURED)


def n_observed_obstacles(world: WorldConfig | None) -> int:
    """How many obstacle rows the structured observation holds (0 without obstacles)."""
    return world.observed_obstacles if world is not None and world.has_obstacles else 0


def _bounds(cfg: SimConfig, world: WorldConfig | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Finite bounds that every reachable state satisfies (Gymnasium warns on infinite ones).

    Nobody starts farther out than the scene's corner and nobody outruns v_pref,
    so positions stay within that distance plus v_pref times the time limit.
    """
    start = max(cfg.circle_radius_m + cfg.position_noise_m * np.sqrt(2.0), cfg.square_width_m / np.sqrt(2.0))
    speed = max(cfg.robot_v_pref, cfg.human_v_pref) * 1.01  # ORCA's float32 output may exceed v_pref slightly
    radius = max(cfg.robot_radius_m, 0.5 if cfg.randomize_human_radius else cfg.human_radius_m)
    if world is not None:
        if world.human_v_pref_range:
            speed = max(speed, world.human_v_pref_range[1] * 1.01)
        if "replay" in world.human_models:
            speed = max(speed, 3.0)  # recorded walkers: faster than anyone walks
        if world.human_radius_range:
            radius = max(radius, world.human_radius_range[1])
    dist = start + speed * cfg.time_limit_s + 1.0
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


def observation_space(kind: str, cfg: SimConfig, world: WorldConfig | None = None) -> spaces.Space:
    """The single-episode observation space of ``kind`` for the world ``cfg`` (float32)."""
    r_low, r_high, h_low, h_high = _bounds(cfg, world)
    n_humans = cfg.n_humans
    if check_observation_kind(kind) == FLAT:
        low = np.concatenate([r_low, np.tile(h_low, n_humans)])
        high = np.concatenate([r_high, np.tile(h_high, n_humans)])
        return spaces.Box(low, high, dtype=np.float32)
    parts = {
        "robot": spaces.Box(r_low, r_high, dtype=np.float32),
        "humans": spaces.Box(np.tile(h_low, (n_humans, 1)), np.tile(h_high, (n_humans, 1)), dtype=np.float32),
        "mask": spaces.Box(0.0, 1.0, (n_humans,), dtype=np.float32),
    }
    k = n_observed_obstacles(world)
    if k:
        parts["obstacles"] = spaces.Box(np.tile(h_low, (k, 1)), np.tile(h_high, (k, 1)), dtype=np.float32)
        parts["obstacle_mask"] = spaces.Box(0.0, 1.0, (k,), dtype=np.float32)
    return spaces.Dict(parts)


def encode(state: CrowdState, kind: str, n_obstacles: int = 0) -> np.ndarray | dict[str, np.ndarray]:
    """Observations of all B episodes: (B, 9 + 5N) for flat, a dict of (B, ...) arrays for structured.

    ``n_obstacles`` (:func:`n_observed_obstacles`) adds that many obstacle rows to a structured observation.
    """
    out = encode_arrays(state.robot_full(), state.humans_observable(), kind)
    if n_obstacles and kind != FLAT:
        rows, mask = state.obstacle_entities(n_obstacles)
        out["obstacles"], out["obstacle_mask"] = rows.astype(np.float32), mask.astype(np.float32)
    return out


def encode_one(state: CrowdState, kind: str, n_obstacles: int = 0) -> np.ndarray | dict[str, np.ndarray]:
    """``select(encode(state, kind, n_obstacles), 0)`` for a one-slot state, in two numpy calls instead of ~20.

    The single env's step pays numpy's per-call cost for every array built, so this
    casts straight from the state's arrays into the float32 layout (the same rounding).
    """
    f32 = np.float32
    humans = np.concatenate(
        (state.human_pos[0], state.human_vel[0], state.human_radius[0][:, None]), axis=1, dtype=f32, casting="same_kind"
    )
    robot = (
        state.robot_pos[0],
        state.robot_vel[0],
        state.robot_radius,
        state.robot_goal[0],
        state.robot_v_pref,
        state.robot_theta,
    )
    if kind == FLAT:
        return np.concatenate((*robot, humans.ravel()), dtype=f32, casting="same_kind")
    out = {"robot": np.concatenate(robot, dtype=f32, casting="same_kind"), "humans": humans}
    out["mask"] = np.ones(humans.shape[0], dtype=f32)
    if n_obstacles:
        rows, mask = state.obstacle_entities(n_obstacles)
        out["obstacles"], out["obstacle_mask"] = rows[0].astype(f32), mask[0].astype(f32)
    return out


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
