"""Static obstacles: polygons and line segments, and the distances the simulator needs from them.

An obstacle is a ``(V, 2)`` vertex array: two vertices are a line segment (a thin wall),
three or more a closed polygon (a pillar, a table). Everything else works on the
obstacles' edges as one ``(M, 2, 2)`` segment array, so walls and polygons are
treated alike: an agent collides with an obstacle when its disc touches an edge.
A disc cannot be inside a polygon without touching an edge unless it started
there, and scenes never start anyone inside one (``inside_any``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

NO_SEGMENTS = np.zeros((0, 2, 2))


def as_obstacle(vertices) -> np.ndarray:
    """A validated ``(V, 2)`` float array, V >= 2; polygons are returned counter-clockwise (RVO2's order)."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) < 2 or not np.all(np.isfinite(v)):
        raise ValueError("an obstacle needs at least two finite vertices")
    if len(v) >= 3:
        x, y = v[:, 0], v[:, 1]
        area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
        if abs(area2) < 1e-12:
            raise ValueError("a polygon obstacle must enclose an area")
        if area2 < 0:
            v = v[::-1].copy()
    return v


def segments_of(obstacles: Sequence[np.ndarray]) -> np.ndarray:
    """All edges ``(M, 2, 2)``: one per segment obstacle, V per polygon (closed)."""
    out = []
    for v in obstacles:
        if len(v) == 2:
            out.append(v[None])
        else:
            out.append(np.stack([v, np.roll(v, -1, axis=0)], axis=1))
    return np.concatenate(out) if out else NO_SEGMENTS.copy()


def box(cx: float, cy: float, width: float, height: float) -> np.ndarray:
    """An axis-aligned rectangle centred at ``(cx, cy)``, counter-clockwise."""
    w, h = width / 2, height / 2
    return np.array([[cx - w, cy - h], [cx + w, cy - h], [cx + w, cy + h], [cx - w, cy + h]])


def _offsets(points: np.ndarray, segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Components ``(..., M)`` of the vector from each segment's nearest point to each point.

    Written with plain ufuncs (no einsum or norm): these run many times a step on small arrays.
    """
    p = np.asarray(points, dtype=float)
    ax, ay = segments[:, 0, 0], segments[:, 0, 1]
    abx, aby = segments[:, 1, 0] - ax, segments[:, 1, 1] - ay
    len_sq = abx * abx + aby * aby
    len_sq[len_sq == 0.0] = 1.0  # a degenerate segment is its point (t = 0)
    apx, apy = p[..., 0, None] - ax, p[..., 1, None] - ay
    t = (apx * abx + apy * aby) / len_sq
    np.clip(t, 0.0, 1.0, out=t)
    return apx - t * abx, apy - t * aby


def point_segment_distance(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance from each point ``(..., 2)`` to each segment ``(M, 2, 2)``: shape ``(..., M)``."""
    dx, dy = _offsets(points, segments)
    return np.sqrt(dx * dx + dy * dy)


def nearest_points(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """The nearest point of each segment to each point: ``(..., M, 2)``."""
    dx, dy = _offsets(points, segments)
    p = np.asarray(points, dtype=float)[..., None, :]
    return p - np.stack([dx, dy], axis=-1)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def sweep_distance(start: np.ndarray, end: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Smallest distance between the path ``start -> end`` ``(..., 2)`` and each segment: ``(..., M)``.

    An agent moving at constant velocity over a step sweeps the segment from its
    start to its end position, so this is the obstacle analogue of the closest
    approach used for humans: a fast crossing of a thin wall gives 0, not the
    distances at the two ends. Two segments that do not cross are nearest at an
    endpoint of one of them.
    """
    p0 = np.asarray(start, dtype=float)
    p1 = np.asarray(end, dtype=float)
    m = segments.shape[0]
    if m == 0:
        return np.zeros(p0.shape[:-1] + (0,))
    path = np.stack([p0, p1], axis=-2)  # (..., 2, 2)
    d = point_segment_distance(path, segments).min(axis=-2)  # the path's ends to each segment
    ends = point_segment_distance(segments.reshape(-1, 2), path.reshape(-1, 2, 2))  # (2M, P)
    d = np.minimum(d, ends.reshape(m, 2, -1).min(axis=1).T.reshape(d.shape))  # the segments' ends to the path
    # Proper crossing: the endpoints of each segment lie strictly on opposite sides of the other.
    a, b = segments[:, 0], segments[:, 1]
    r = (p1 - p0)[..., None, :]
    s = b - a
    q0 = p0[..., None, :]
    c1, c2 = _cross(r, a - q0), _cross(r, b - q0)
    c3, c4 = _cross(s, q0 - a), _cross(s, q0 + r - a)
    crossing = (c1 * c2 < 0) & (c3 * c4 < 0)
    return np.where(crossing, 0.0, d)


def inside_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Whether each point ``(..., 2)`` is strictly inside a polygon (even-odd ray casting)."""
    p = np.asarray(points, dtype=float)
    x, y = p[..., 0:1], p[..., 1:2]
    a, b = polygon, np.roll(polygon, -1, axis=0)
    straddles = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return np.count_nonzero(straddles & (x < x_cross), axis=-1) % 2 == 1


def inside_any(points: np.ndarray, obstacles: Sequence[np.ndarray]) -> np.ndarray:
    """Whether each point is inside any polygon obstacle (segments have no inside)."""
    p = np.asarray(points, dtype=float)
    out = np.zeros(p.shape[:-1], dtype=bool)
    for v in obstacles:
        if len(v) >= 3:
            out |= inside_polygon(p, v)
    return out


def is_clear(points: np.ndarray, obstacles: Sequence[np.ndarray], segments: np.ndarray, gap_m) -> bool:
    """Whether every point lies outside every polygon and at least ``gap_m`` from every edge.

    Cheaper than :func:`clearance` for rejection sampling: the inside test runs only when the distance test passes.
    """
    if segments.shape[0] == 0:
        return True
    p = np.asarray(points, dtype=float)
    if (point_segment_distance(p, segments).min(axis=-1) < gap_m).any():
        return False
    return not inside_any(p, obstacles).any()


def clearance(points: np.ndarray, obstacles: Sequence[np.ndarray], segments: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest obstacle edge, negative inside a polygon; inf without obstacles."""
    p = np.asarray(points, dtype=float)
    if segments.shape[0] == 0:
        return np.full(p.shape[:-1], np.inf)
    d = point_segment_distance(p, segments).min(axis=-1)
    return np.where(inside_any(p, obstacles), -d, d)
