"""The ORCA robot (the paper's first baseline): RVO2 toward the goal among the observed humans.

Humans' goals are unknown to the robot, so their preferred velocities are taken
to be their current velocities (as CrowdNav does). ORCA assumes every agent
takes half of the avoidance: with an invisible robot that assumption fails,
which is why ORCA's success drops to about 0.43 in CrowdNav's setting.

Among static obstacles (``Observation.obstacle_shapes``, the scene's map) the
robot does what the ORCA humans do: RVO2 gets the obstacles through its own
obstacle support, and the preferred velocity points at the next waypoint of a
shortest route round them (:class:`~crowdplan.sim.routes.RouteGraph`, the humans'
planner), replanned from where the robot is at every step. Without the route,
ORCA stalls in front of a pillar on its straight line. Open scenes take the
original code path unchanged.
"""

from __future__ import annotations

import numpy as np

from crowdplan import types as T
from crowdplan.config import OrcaConfig
from crowdplan.policies.base import Observation, PolicyOutput
from crowdplan.sim.geometry import preferred_velocity
from crowdplan.sim.kinematics import limit_turn
from crowdplan.sim.orca import one_step_velocities
from crowdplan.sim.routes import RouteCache


class OrcaPolicy:
    """ORCA robot policy.

    Args:
        cfg: ORCA parameters; ``robot_safety_space_m`` inflates every agent's radius in the robot's ORCA.
    """

    name = "orca"

    def __init__(self, cfg: OrcaConfig | None = None) -> None:
        self.cfg = cfg or OrcaConfig()
        self._routes = RouteCache()  # a map's route graph is built once, not every step

    def _waypoint_preference(self, robot: np.ndarray, shapes: tuple[np.ndarray, ...]) -> np.ndarray:
        """Preferred velocity (2,) toward the next waypoint of a shortest route round the obstacles.

        The goal itself slows the robot in its last metre as in open scenes; an
        intermediate waypoint is approached at full speed. With no route from here
        (pressed against a wall) the robot heads for the goal and lets ORCA slide it.
        """
        pos, goal, v_pref = robot[T.R_PX : T.R_PY + 1], robot[T.R_GX : T.R_GY + 1], robot[T.R_VPREF]
        radius = float(robot[T.R_RADIUS]) + self.cfg.robot_safety_space_m
        route = self._routes.graph(shapes, radius).route(pos, goal)
        if route is None or len(route) == 1:
            return preferred_velocity(pos, goal, v_pref)
        delta = route[0] - pos
        dist = float(np.hypot(*delta))
        return delta * (float(v_pref) / dist) if dist > 1e-9 else np.zeros(2)

    def act(self, obs: Observation, rng: np.random.Generator | None = None) -> PolicyOutput:
        robot, humans = obs.robot, obs.humans
        b = robot.shape[0]
        pref = preferred_velocity(robot[:, T.R_PX : T.R_PY + 1], robot[:, T.R_GX : T.R_GY + 1], robot[:, T.R_VPREF])
        out = np.zeros((b, 2))
        safety = self.cfg.robot_safety_space_m
        maps = obs.obstacle_shapes
        for i in range(b):
            shapes = maps[i] if maps is not None else ()
            if shapes:
                pref[i] = self._waypoint_preference(robot[i], shapes)
            seen = humans[i]
            if (seen[:, T.H_RADIUS] < 0).any():  # absent from a replayed scene: no one
                seen = seen[seen[:, T.H_RADIUS] >= 0]
            pos = np.concatenate([robot[i : i + 1, T.R_PX : T.R_PY + 1], seen[:, T.H_PX : T.H_PY + 1]])
            vel = np.concatenate([robot[i : i + 1, T.R_VX : T.R_VY + 1], seen[:, T.H_VX : T.H_VY + 1]])
            # CrowdNav inflates every agent by the safety space, and gives humans the robot's max speed.
            radius = np.concatenate([[robot[i, T.R_RADIUS]], seen[:, T.H_RADIUS]]) + safety
            speed = np.full(len(pos), robot[i, T.R_VPREF])
            prefs = np.concatenate([pref[i : i + 1], seen[:, T.H_VX : T.H_VY + 1]])
            out[i] = one_step_velocities(self.cfg, obs.time_step_s, pos, vel, radius, speed, prefs, 0, shapes)
        # RVO2's fallback linear program can exceed the max speed slightly when infeasible.
        speed = np.linalg.norm(out, axis=1)
        vmax = robot[:, T.R_VPREF]
        out *= np.where(speed > vmax, vmax / np.maximum(speed, 1e-12), 1.0)[:, None]
        out = limit_turn(out, robot[:, T.R_THETA], obs.max_turn_rad)  # a unicycle turns toward ORCA's velocity
        return PolicyOutput(velocities=out, action_index=np.full(b, -1))
