"""Observation spaces and encoders shared by the single and the vector env.

``"flat"`` is the paper's joint state (§II): the robot's full state followed by
every human's observable state, 9 + 5 N floats, in the world frame. ``"structured"``
keeps the parts apart for policies that treat humans as a set (attention,
pooling); its mask marks the rows that are real humans: every row, except in a
replayed scene (``world.tracks_mode = "scene"``), where a pedestrian not in the scene
is a row of radius −1 (:data:`crowdplan.types.ABSENT_RADIUS`) and mask 0.

In a scene with static obstacles (``[world]``, issue 17) the structured
observation also holds ``"obstacles"``: the robot's ``world.observed_obstacles``
nearest obstacle edges, each as its point nearest the robot in the human layout
with zero velocity and radius, so an encoder that reads humans as a set can read
them as standing entities; ``"obstacle_mask"`` marks the real rows. The flat
joint state is the paper's and stays without them (docs/world.md).

``"robot_centric"`` is for learners without the paper's hand-made features (PPO from
scratch, docs/learning-from-scratch.md): the world-frame joint state makes an MLP learn
the rotation to the goal from data, which it did not within 1M steps. It is flat,
7 + 6 N floats, in the goal frame (x towards the goal, the robot at the origin), as
SARL's rotated state: goal distance, v_pref, radius, velocity, cos/sin of the heading;
then each human's position, velocity, radius and surface gap, nearest first. The
discrete actions' headings are then read in the same frame (:func:`action_frame`), so
"straight to the goal" is one fixed action; the obstacles stay out, as in ``"flat"``.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from crowdplan import types as T
from crowdplan.config import SimConfig, WorldConfig
from crowdplan.errors import CrowdplanError
from crowdplan.sim import CrowdState
from crowdplan.sim.geometry import rotate_vectors

FLAT, STRUCTURED, ROBOT_CENTRIC = "flat", "structured", "robot_centric"
OBSERVATIONS = (FLAT, STRUCTURED, ROBOT_CENTRIC)
CENTRIC_ROBOT_DIM, CENTRIC_HUMAN_DIM = 7, 6  # robot-centric floats: robot, then each human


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
    h_low[T.H_RADIUS] = T.ABSENT_RADIUS if world is not None and world.tracks_mode == "scene" else 0.0
    return r_low, r_high, h_low, h_high


def check_observation_kind(kind: str) -> str:
    if kind not in OBSERVATIONS:
        raise CrowdplanError(f"unknown observation {kind!r}; use one of {', '.join(OBSERVATIONS)}")
    return kind


def observation_space(kind: str, cfg: SimConfig, world: WorldConfig | None = None) -> spaces.Space:
    """The single-episode observation space of ``kind`` for the world ``cfg`` (float32)."""
    r_low, r_high, h_low, h_high = _bounds(cfg, world)
    n_humans = cfg.n_humans
    if check_observation_kind(kind) == ROBOT_CENTRIC:
        return _centric_space(r_high, h_high, n_humans)
    if kind == FLAT:
        low = np.concatenate([r_low, np.tile(h_low, n_humans)])
        high = np.concatenate([r_high, np.tile(h_high, n_humans)])
        return spaces.Box(low, high, dtype=np.float32)
    parts: dict[str, spaces.Space] = {
        "robot": spaces.Box(r_low, r_high, dtype=np.float32),
        "humans": spaces.Box(np.tile(h_low, (n_humans, 1)), np.tile(h_high, (n_humans, 1)), dtype=np.float32),
        "mask": spaces.Box(0.0, 1.0, (n_humans,), dtype=np.float32),
    }
    k = n_observed_obstacles(world)
    if k:
        parts["obstacles"] = spaces.Box(np.tile(h_low, (k, 1)), np.tile(h_high, (k, 1)), dtype=np.float32)
        parts["obstacle_mask"] = spaces.Box(0.0, 1.0, (k,), dtype=np.float32)
    return spaces.Dict(parts)


def _centric_space(r_high: np.ndarray, h_high: np.ndarray, n_humans: int) -> spaces.Box:
    """Bounds of the robot-centric layout; its first bound is 0 (a distance), which tells it from ``"flat"``."""
    dist, speed, radius = 2.0 * r_high[T.R_PX], r_high[T.R_VX], h_high[T.H_RADIUS]
    r_high_c = np.array([dist, r_high[T.R_VPREF], r_high[T.R_RADIUS], speed, speed, 1.0, 1.0], dtype=np.float32)
    r_low_c = np.array([0.0, 0.0, 0.0, -speed, -speed, -1.0, -1.0], dtype=np.float32)
    h_high_c = np.array([dist, dist, 2 * speed, 2 * speed, radius, dist], dtype=np.float32)
    h_low_c = np.array([-dist, -dist, -2 * speed, -2 * speed, 0.0, -dist], dtype=np.float32)
    low = np.concatenate([r_low_c, np.tile(h_low_c, n_humans)])
    high = np.concatenate([r_high_c, np.tile(h_high_c, n_humans)])
    return spaces.Box(low, high, dtype=np.float32)


def kind_of_space(space: spaces.Space) -> str:
    """The observation kind that made ``space``: Dict is structured, a Box whose first low bound is 0 robot-centric."""
    if isinstance(space, spaces.Dict):
        return STRUCTURED
    low = np.asarray(getattr(space, "low", [-1.0])).reshape(-1)
    return ROBOT_CENTRIC if low.size and low[0] == 0.0 else FLAT


def goal_angle(robot: np.ndarray) -> np.ndarray:
    """Direction (B,) from each robot full state's position to its goal: the robot-centric frame's x axis."""
    robot = np.asarray(robot, dtype=float)
    return np.arctan2(robot[:, T.R_GY] - robot[:, T.R_PY], robot[:, T.R_GX] - robot[:, T.R_PX])


def action_frame(kind: str, robot: np.ndarray) -> np.ndarray | float:
    """Angle by which a holonomic robot's action headings turn into the world frame: the goal direction when
    the observation is robot-centric, else 0 (the world frame, the paper's action set)."""
    return goal_angle(robot) if kind == ROBOT_CENTRIC else 0.0


def _centric(robot: np.ndarray, humans: np.ndarray) -> np.ndarray:
    """The robot-centric layout (B, 7 + 6N) of robot full states (B, 9) and human observable states (B, N, 5)."""
    robot = np.asarray(robot, dtype=float)
    humans = np.asarray(humans, dtype=float)
    b, n = humans.shape[:2]
    back = -goal_angle(robot)  # world to goal frame
    goal = robot[:, [T.R_GX, T.R_GY]] - robot[:, [T.R_PX, T.R_PY]]
    out = np.empty((b, CENTRIC_ROBOT_DIM + CENTRIC_HUMAN_DIM * n))
    out[:, 0] = np.hypot(goal[:, 0], goal[:, 1])
    out[:, 1], out[:, 2] = robot[:, T.R_VPREF], robot[:, T.R_RADIUS]
    out[:, 3:5] = rotate_vectors(robot[:, [T.R_VX, T.R_VY]], back)
    heading = robot[:, T.R_THETA] + back
    out[:, 5], out[:, 6] = np.cos(heading), np.sin(heading)
    if n:
        rel = humans[..., [T.H_PX, T.H_PY]] - robot[:, None, [T.R_PX, T.R_PY]]
        rows = np.empty((b, n, CENTRIC_HUMAN_DIM))
        rows[..., 0:2] = rotate_vectors(rel, back[:, None])
        rows[..., 2:4] = rotate_vectors(humans[..., [T.H_VX, T.H_VY]], back[:, None])
        rows[..., 4] = humans[..., T.H_RADIUS]
        rows[..., 5] = np.hypot(rel[..., 0], rel[..., 1]) - humans[..., T.H_RADIUS] - robot[:, None, T.R_RADIUS]
        order = np.argsort(rows[..., 5], axis=1, kind="stable")  # nearest first
        out[:, CENTRIC_ROBOT_DIM:] = np.take_along_axis(rows, order[..., None], axis=1).reshape(b, -1)
    return out.astype(np.float32)


def encode(state: CrowdState, kind: str, n_obstacles: int = 0) -> np.ndarray | dict[str, np.ndarray]:
    """Observations of all B episodes: (B, 9 + 5N) for flat, a dict of (B, ...) arrays for structured.

    ``n_obstacles`` (:func:`n_observed_obstacles`) adds that many obstacle rows to a structured observation.
    """
    out = encode_arrays(state.robot_full(), state.humans_observable(), kind)
    if n_obstacles and kind == STRUCTURED:
        rows, mask = state.obstacle_entities(n_obstacles)
        out["obstacles"], out["obstacle_mask"] = rows.astype(np.float32), mask.astype(np.float32)
    return out


def encode_one(state: CrowdState, kind: str, n_obstacles: int = 0) -> np.ndarray | dict[str, np.ndarray]:
    """``select(encode(state, kind, n_obstacles), 0)`` for a one-slot state, in two numpy calls instead of ~20.

    The single env's step pays numpy's per-call cost for every array built, so this
    casts straight from the state's arrays into the float32 layout (the same rounding).
    """
    if kind == ROBOT_CENTRIC:  # rotated into the goal frame: the batched encoder's arithmetic
        return select(encode(state, kind, n_obstacles), 0)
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
    out["mask"] = (humans[:, T.H_RADIUS] >= 0).astype(f32)  # 0: absent from a replayed scene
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
    if kind == ROBOT_CENTRIC:
        return _centric(robot, humans)
    return {"robot": robot, "humans": humans, "mask": (humans[..., T.H_RADIUS] >= 0).astype(np.float32)}


def select(obs: np.ndarray | dict[str, np.ndarray], row: int) -> np.ndarray | dict[str, np.ndarray]:
    """One episode's observation out of a batched one."""
    if isinstance(obs, dict):
        return {k: v[row] for k, v in obs.items()}
    return obs[row]
