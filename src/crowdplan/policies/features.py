"""Robot-centred encodings of the joint state (numpy; shared by DVL and A2CMP).

The frame is CADRL's and CrowdNav's: origin at the robot, x axis toward its
goal. Humans are ordered nearest first, so each input slot has a stable
meaning for a fixed-size network.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from crowdplan import types as T

# Robot features of the value network (CrowdNav's rotated self state).
SELF_FEATURES = ("dist_to_goal", "v_pref", "theta", "radius", "vx", "vy")
# Per-human features of the value network.
HUMAN_FEATURES = ("px", "py", "vx", "vy", "radius", "dist", "radius_sum")


def _frame(robot: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    dx = robot[..., T.R_GX] - robot[..., T.R_PX]
    dy = robot[..., T.R_GY] - robot[..., T.R_PY]
    rot = np.arctan2(dy, dx)
    return np.cos(rot), np.sin(rot), np.hypot(dx, dy), rot


def _rotate(x: np.ndarray, y: np.ndarray, c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return x * c + y * s, y * c - x * s


def nearest_first(robot: np.ndarray, humans: np.ndarray) -> np.ndarray:
    """Indices (..., N) that order the humans by distance to the robot."""
    d = np.hypot(humans[..., T.H_PX] - robot[..., None, T.R_PX], humans[..., T.H_PY] - robot[..., None, T.R_PY])
    return np.argsort(d, axis=-1, kind="stable")


def value_features(
    robot: np.ndarray, humans: np.ndarray, heading: bool = True, order: np.ndarray | None = None
) -> np.ndarray:
    """DVL input: 6 rotated robot features + 7 per human, nearest first. Shape (..., 6 + 7N).

    ``heading=False`` zeroes the robot's heading feature, as CrowdNav does for holonomic robots.
    ``order`` (..., N) overrides the slot of each human (default: nearest first for each state).
    """
    c, s, dg, rot = _frame(robot)
    vx, vy = _rotate(robot[..., T.R_VX], robot[..., T.R_VY], c, s)
    theta = _wrap(robot[..., T.R_THETA] - rot) if heading else np.zeros_like(dg)
    self_f = np.stack([dg, robot[..., T.R_VPREF], theta, robot[..., T.R_RADIUS], vx, vy], axis=-1)
    if humans.shape[-2] == 0:
        return self_f
    order = nearest_first(robot, humans) if order is None else order
    h = np.take_along_axis(humans, order[..., None], axis=-2)
    relx = h[..., T.H_PX] - robot[..., None, T.R_PX]
    rely = h[..., T.H_PY] - robot[..., None, T.R_PY]
    px, py = _rotate(relx, rely, c[..., None], s[..., None])
    hvx, hvy = _rotate(h[..., T.H_VX], h[..., T.H_VY], c[..., None], s[..., None])
    dist = np.hypot(relx, rely)
    hf = np.stack(
        [px, py, hvx, hvy, h[..., T.H_RADIUS], dist, h[..., T.H_RADIUS] + robot[..., None, T.R_RADIUS]], axis=-1
    )
    return np.concatenate([self_f, hf.reshape(*hf.shape[:-2], -1)], axis=-1)


def joint_state(robot: np.ndarray, humans: np.ndarray, frame: str = "robot_centric") -> np.ndarray:
    """The paper's joint state, 9 + 5N values in the layout of §IV.A.

    ``frame="world"`` is the raw concatenation. ``"robot_centric"`` keeps the same
    layout and size but expresses every position and velocity in the robot's
    goal-aligned frame (robot at the origin, goal at (d_g, 0)) with humans
    nearest first: a normalisation the paper allows (docs/paper-choices.md).
    """
    if frame == "world":
        return np.concatenate([robot, humans.reshape(*humans.shape[:-2], -1)], axis=-1)
    c, s, dg, rot = _frame(robot)
    out_r = np.zeros_like(robot)
    out_r[..., T.R_VX], out_r[..., T.R_VY] = _rotate(robot[..., T.R_VX], robot[..., T.R_VY], c, s)
    out_r[..., T.R_RADIUS] = robot[..., T.R_RADIUS]
    out_r[..., T.R_GX] = dg
    out_r[..., T.R_VPREF] = robot[..., T.R_VPREF]
    out_r[..., T.R_THETA] = _wrap(robot[..., T.R_THETA] - rot)
    if humans.shape[-2] == 0:
        return out_r
    order = nearest_first(robot, humans)
    h = np.take_along_axis(humans, order[..., None], axis=-2)
    out_h = np.empty_like(h)
    out_h[..., T.H_PX], out_h[..., T.H_PY] = _rotate(
        h[..., T.H_PX] - robot[..., None, T.R_PX], h[..., T.H_PY] - robot[..., None, T.R_PY], c[..., None], s[..., None]
    )
    out_h[..., T.H_VX], out_h[..., T.H_VY] = _rotate(h[..., T.H_VX], h[..., T.H_VY], c[..., None], s[..., None])
    out_h[..., T.H_RADIUS] = h[..., T.H_RADIUS]
    return np.concatenate([out_r, out_h.reshape(*out_h.shape[:-2], -1)], axis=-1)


def joint_state_row(robot: np.ndarray, humans: np.ndarray) -> list[float]:
    """:func:`joint_state` (robot-centred) of one robot (9,) and its humans (N, 5), as Python floats.

    Why a second spelling: at batch size 1 (a deployed robot, the decision-time
    benchmark) numpy's per-call overhead is most of the encoding's cost, and the same
    arithmetic on Python floats is several times faster. Tests hold it to
    :func:`joint_state`.
    """
    px, py, vx, vy, radius, gx, gy, v_pref, theta = robot.tolist()
    dx, dy = gx - px, gy - py
    rot = math.atan2(dy, dx)
    c, s = math.cos(rot), math.sin(rot)
    heading = (theta - rot + math.pi) % (2.0 * math.pi) - math.pi
    out = [0.0, 0.0, vx * c + vy * s, vy * c - vx * s, radius, math.hypot(dx, dy), 0.0, v_pref, heading]
    rows = humans.tolist()
    for _, i in sorted((math.hypot(h[0] - px, h[1] - py), i) for i, h in enumerate(rows)):  # nearest first, stable
        hx, hy, hvx, hvy, hr = rows[i]
        rx, ry = hx - px, hy - py
        out += (rx * c + ry * s, ry * c - rx * s, hvx * c + hvy * s, hvy * c - hvx * s, hr)
    return out


@functools.lru_cache(maxsize=64)
def mirror_signs(dim: int) -> np.ndarray:
    """Signs (dim,) that reflect value features across the robot-goal line (y -> -y); read-only.

    The scene has that symmetry: reflecting every agent's position and velocity gives an
    equally good state, so V(s) = V(M s). The robot's heading and lateral velocity and each
    human's lateral position and velocity change sign; distances, radii and x parts do not.
    Cached: DVL mirrors every lookahead and minibatch, and building the signs cost more
    than applying them.
    """
    if dim < len(SELF_FEATURES) or (dim - len(SELF_FEATURES)) % len(HUMAN_FEATURES):
        raise ValueError(f"{dim} is not a value-feature width (6 + 7 per human)")
    signs = np.ones(dim, dtype=np.float32)
    signs[[SELF_FEATURES.index("theta"), SELF_FEATURES.index("vy")]] = -1.0
    human = signs[len(SELF_FEATURES) :].reshape(-1, len(HUMAN_FEATURES))
    human[:, [HUMAN_FEATURES.index("py"), HUMAN_FEATURES.index("vy")]] = -1.0
    signs.flags.writeable = False
    return signs


def mirror_features(feats: np.ndarray) -> np.ndarray:
    """Value features (..., D) of the scene reflected across the robot-goal line.

    Equal to :func:`value_features` of the mirrored scene, the heading re-wrapped into [-pi, pi).
    """
    out = feats * mirror_signs(feats.shape[-1])
    i = SELF_FEATURES.index("theta")
    out[..., i] = _wrap(out[..., i])
    return out


def goal_angle(robot: np.ndarray) -> np.ndarray:
    """Direction of the goal seen from the robot: the rotation of the robot-centred frame."""
    return np.arctan2(robot[..., T.R_GY] - robot[..., T.R_PY], robot[..., T.R_GX] - robot[..., T.R_PX])


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def value_input_dim(n_humans: int) -> int:
    return len(SELF_FEATURES) + len(HUMAN_FEATURES) * n_humans
