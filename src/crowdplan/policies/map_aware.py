"""A learned crowd policy among static obstacles: a route for where to go, obstacle edges to steer round.

The learned policies read a robot, its goal and a crowd. Among walls that is not
enough: the goal may lie behind a wall, and the network has never seen one. So,
as a robot's navigation stack would, the map is split between a global planner
and the local, learned one (docs/world.md, "Learned policies among obstacles"):

- **Where to go.** The goal the network sees is a subgoal on the shortest route
  round the obstacles (:class:`~crowdplan.sim.routes.RouteGraph`, the ORCA robot's
  and the humans' planner), replanned from the robot's position at every step. An
  intermediate waypoint is pushed ``lookahead_m`` out along the robot's line to it,
  so that the network, which slows near its goal, does not slow at a corner.
- **What to avoid.** The robot's nearest obstacle edges (``Observation.obstacles``,
  each edge's point nearest the robot) join the crowd as standing entities; a
  crowd-size-free network (attention) reads them like standing humans. Each is a
  disc of ``edge_radius_m`` (a human's size) placed just behind its edge point,
  so that the disc's surface is where the wall is: networks trained among humans
  of one radius read a point of no size as a human of that radius, and then a
  1.2 m doorway looks shut (measured, docs/world.md). Rows past a scene's edge
  count repeat its nearest edge, so padding adds no entity of its own.
- **No heading.** A holonomic robot's heading is only its last velocity's
  direction; ``heading=False`` shows the network the subgoal's direction instead, so
  a model trained this way cannot depend on it (CrowdNav keeps it fixed).

In an open scene without these (no map, no heading change) the wrapped policy
acts exactly as the inner one.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from crowdplan import types as T
from crowdplan.policies.base import Observation, Policy, PolicyOutput
from crowdplan.sim.routes import RouteCache

LOOKAHEAD_M = 2.0  # how far out an intermediate waypoint is placed, along the robot's line to it
EDGE_RADIUS_M = 0.3  # an edge point is shown as a disc this size (the humans' radius), its surface at the point


class MapAware:
    """Wraps a crowd-size-free policy: subgoals from the map, obstacle edges as standing entities.

    Args:
        inner: the learned policy; it must read any number of entities (``crowd_size_free``).
        lookahead_m: distance from the robot at which an intermediate subgoal is placed (at least the waypoint's).
        heading: show a holonomic robot's heading; False replaces it by the subgoal's direction.
        safety_m: extra radius the route keeps from every obstacle edge.
        edge_radius_m: radius of the disc that stands for an edge point (0: the point itself).
    """

    def __init__(
        self,
        inner: Policy,
        lookahead_m: float = LOOKAHEAD_M,
        heading: bool = False,
        safety_m: float = 0.05,
        edge_radius_m: float = EDGE_RADIUS_M,
    ) -> None:
        if not _crowd_size_free(inner):
            from crowdplan.errors import CrowdplanError

            raise CrowdplanError(
                f"policy {inner.name!r} reads a fixed number of humans, so it cannot take obstacle edges as "
                "entities; use an attention model (sarl or a2cmp_attention)"
            )
        self.inner, self.lookahead_m, self.heading, self.safety_m = inner, float(lookahead_m), heading, safety_m
        self.edge_radius_m = float(edge_radius_m)
        self.name = inner.name
        self.crowd_size_free = True
        self._routes = RouteCache()

    def __getattr__(self, item: str):  # actions, checkpoint_meta, ... of the inner policy
        if item == "inner":
            raise AttributeError(item)
        return getattr(self.inner, item)

    def subgoals(self, obs: Observation) -> np.ndarray:
        """The goal (B, 2) each network sees: the real goal, or a point toward its next waypoint."""
        robot = obs.robot
        out = robot[:, T.R_GX : T.R_GY + 1].copy()
        if obs.obstacle_shapes is None:
            return out
        for i, shapes in enumerate(obs.obstacle_shapes):
            if not shapes:
                continue
            pos = robot[i, T.R_PX : T.R_PY + 1]
            graph = self._routes.graph(shapes, float(robot[i, T.R_RADIUS]) + self.safety_m)
            route = graph.route(pos, out[i])
            if route is None or len(route) == 1:  # goal in sight, or pressed to a wall: head for the goal
                continue
            delta = route[0] - pos
            dist = float(np.hypot(*delta))
            if dist > 1e-9:
                out[i] = pos + delta * (max(dist, self.lookahead_m) / dist)
        return out

    def view(self, obs: Observation) -> Observation:
        """The observation the inner policy gets: subgoal, heading and obstacle entities folded in."""
        robot = obs.robot.copy()
        robot[:, T.R_GX : T.R_GY + 1] = self.subgoals(obs)
        if obs.max_turn_rad is None and not self.heading:
            goal = robot[:, T.R_GX : T.R_GY + 1] - robot[:, T.R_PX : T.R_PY + 1]
            robot[:, T.R_THETA] = np.arctan2(goal[:, 1], goal[:, 0])
        humans = obs.humans
        if obs.obstacles is not None and obs.obstacles.shape[1]:
            humans = np.concatenate([humans, self._edge_entities(obs)], axis=1)
        return Observation(robot, humans, obs.time_step_s, obs.max_turn_rad)

    def _edge_entities(self, obs: Observation) -> np.ndarray:
        rows = np.array(obs.obstacles, dtype=float)
        mask = np.ones(rows.shape[:2], bool) if obs.obstacle_mask is None else np.asarray(obs.obstacle_mask) > 0
        for i in np.flatnonzero(~mask.all(axis=1)):
            real = np.flatnonzero(mask[i])
            if len(real):
                rows[i, ~mask[i]] = rows[i, real[0]]
            else:  # a slot with no edge at all: a point far behind the robot, which nothing reads as near
                rows[i] = 0.0
                rows[i, :, T.H_PX : T.H_PY + 1] = obs.robot[i, T.R_PX : T.R_PY + 1] + 50.0
        if self.edge_radius_m > 0:  # a disc behind each edge point, its surface at the point
            away = rows[..., T.H_PX : T.H_PY + 1] - obs.robot[:, None, T.R_PX : T.R_PY + 1]
            dist = np.linalg.norm(away, axis=-1, keepdims=True)
            rows[..., T.H_PX : T.H_PY + 1] += away * (self.edge_radius_m / np.maximum(dist, 1e-9))
            rows[..., T.H_RADIUS] = self.edge_radius_m
        return rows

    def act(self, obs: Observation, rng: np.random.Generator) -> PolicyOutput:
        seen = self.view(obs)
        out = self.inner.act(seen, rng)
        # what the network read, for a trainer that stores it (crowdplan.training.a2cmp)
        extras = {**out.extras, "seen_robot": seen.robot, "seen_humans": seen.humans}
        return dataclasses.replace(out, extras=extras)


def _crowd_size_free(policy: Policy) -> bool:
    """Whether one set of the policy's weights reads any number of entities (DVL says so, A2CMP's net does)."""
    if getattr(policy, "crowd_size_free", False):
        return True
    net = getattr(policy, "net", None)
    return bool(getattr(net, "crowd_size_free", False))
