"""Routes around static obstacles: shortest paths on a visibility graph, and keeping humans out of walls.

ORCA (and the social force) only avoid collisions locally: a human who heads
straight for a goal behind a pillar stops at the pillar. So every goal-seeking
human follows a route of waypoints, planned once when the episode is drawn,
and heads for the next waypoint it can see. The same planner is the scenes'
validity check: a start whose route does not exist is rejected.

The graph's nodes are points just outside every obstacle corner (offset
diagonally by the agent's radius plus a margin) that are themselves clear of
every obstacle; two nodes are joined when a disc of the agent's radius can
move straight between them (:func:`~crowdplan.sim.obstacles.sweep_distance`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from crowdplan.sim.obstacles import clearance, segments_of, sweep_distance

NODE_OFFSET_M = 0.15  # extra distance beyond the radius at which corner nodes are placed
PATH_MARGIN_M = 0.02  # extra clearance a straight leg keeps from every edge


def clear_path(start: np.ndarray, end: np.ndarray, radius, segments: np.ndarray) -> np.ndarray:
    """Whether a disc of ``radius`` moves from ``start`` to ``end`` (each ``(..., 2)``) without touching an edge."""
    if segments.shape[0] == 0:
        return np.ones(np.shape(start)[:-1], dtype=bool)
    return sweep_distance(start, end, segments).min(axis=-1) >= np.asarray(radius) + PATH_MARGIN_M


class RouteGraph:
    """The visibility graph of one scene for discs of one radius (reused for every agent of that size)."""

    def __init__(self, obstacles: Sequence[np.ndarray], segments: np.ndarray, radius: float) -> None:
        self.obstacles, self.segments, self.radius = obstacles, segments, float(radius)
        corners = np.concatenate([np.asarray(v) for v in obstacles]) if obstacles else np.zeros((0, 2))
        c = self.radius + NODE_OFFSET_M
        offsets = np.array([[c, c], [c, -c], [-c, c], [-c, -c]])
        nodes = (corners[:, None, :] + offsets[None]).reshape(-1, 2)
        if len(nodes):
            nodes = nodes[clearance(nodes, obstacles, segments) >= self.radius + NODE_OFFSET_M / 2]
        self.nodes = nodes
        n = len(nodes)
        i, j = np.triu_indices(n, 1)
        self.edges = np.zeros((n, n), dtype=bool)
        if len(i):
            ok = clear_path(nodes[i], nodes[j], self.radius, segments)
            self.edges[i[ok], j[ok]] = True
            self.edges |= self.edges.T

    def route(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
        """Waypoints ``(K, 2)`` from ``start`` to ``goal`` (the goal last, the start left out), None if none exist."""
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        if bool(clear_path(start, goal, self.radius, self.segments)):
            return goal[None].copy()
        n = len(self.nodes)
        if n == 0:
            return None
        points = np.concatenate([self.nodes, start[None], goal[None]])
        s, g = n, n + 1
        adj = np.zeros((n + 2, n + 2), dtype=bool)
        adj[:n, :n] = self.edges
        adj[s, :n] = clear_path(np.broadcast_to(start, (n, 2)), self.nodes, self.radius, self.segments)
        adj[g, :n] = clear_path(np.broadcast_to(goal, (n, 2)), self.nodes, self.radius, self.segments)
        adj[:n, s], adj[:n, g] = adj[s, :n], adj[g, :n]
        length = np.linalg.norm(points[:, None] - points[None], axis=-1)
        previous = _dijkstra(np.where(adj, length, np.inf), s)
        if previous[g] < 0:
            return None
        path, k = [], g
        while k != s:
            path.append(points[k])
            k = previous[k]
        return np.asarray(path[::-1])


class RouteCache:
    """Route graphs of the maps a planner meets, built once per (map, radius).

    Building a graph takes ~0.1 s and a map's graph never changes, so planners that
    replan every step (the ORCA robot, :class:`~crowdplan.policies.map_aware.MapAware`)
    look it up here; the cache is cleared when it holds ``kept`` graphs.
    """

    def __init__(self, kept: int = 64) -> None:
        self.kept = kept
        self._graphs: dict[tuple[bytes, float], RouteGraph] = {}

    def graph(self, shapes: Sequence[np.ndarray], radius: float) -> RouteGraph:
        key = (b"".join(np.ascontiguousarray(v, dtype=float).tobytes() + b"|" for v in shapes), float(radius))
        graph = self._graphs.get(key)
        if graph is None:
            if len(self._graphs) >= self.kept:
                self._graphs.clear()
            graph = self._graphs[key] = RouteGraph(shapes, segments_of(shapes), radius)
        return graph


def _dijkstra(weights: np.ndarray, source: int) -> np.ndarray:
    """Predecessors on shortest paths from ``source`` over a dense weight matrix (inf: no edge); -1 unreached."""
    n = len(weights)
    dist = np.full(n, np.inf)
    dist[source] = 0.0
    previous = np.full(n, -1)
    done = np.zeros(n, dtype=bool)
    for _ in range(n):
        open_dist = np.where(done, np.inf, dist)
        u = int(np.argmin(open_dist))
        if not np.isfinite(open_dist[u]):
            break
        done[u] = True
        better = ~done & (dist[u] + weights[u] < dist)
        dist[better] = dist[u] + weights[u][better]
        previous[better] = u
    previous[source] = source if n else -1
    return previous


def keep_out_of_walls(
    pos: np.ndarray, vel: np.ndarray, radius: np.ndarray, segments: np.ndarray, dt: float
) -> np.ndarray:
    """Velocities ``(K, 2)`` changed so that no disc's move over the step touches an edge.

    For humans whose own model does not treat walls as hard (social force,
    constant velocity): a move that would touch an edge loses its component
    toward that edge (the human slides along the wall); if that still touches,
    the human waits for the step.
    """
    if segments.shape[0] == 0 or len(pos) == 0:
        return vel
    out = vel.copy()
    for _ in range(2):
        gap = sweep_distance(pos, pos + out * dt, segments) - radius[:, None]
        bad = gap.min(axis=1) < 0.0
        if not bad.any():
            return out
        for i in np.flatnonzero(bad):
            a, b = segments[int(np.argmin(gap[i]))]
            along = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
            out[i] = along * float(np.dot(out[i], along))
    gap = sweep_distance(pos, pos + out * dt, segments).min(axis=1) - radius
    out[gap < 0.0] = 0.0
    return out
