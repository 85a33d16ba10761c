"""The ORCA robot (the paper's first baseline): RVO2 toward the goal among the observed humans.

Humans' goals are unknown to the robot, so their preferred velocities are taken
to be their current velocities (as CrowdNav does). ORCA assumes every agent
takes half of the avoidance: with an invisible robot that assumption fails,
which is why ORCA's success drops to about 0.43 in CrowdNav's setting.
"""

from __future__ import annotations

import numpy as np

from crowdplan import types as T
from crowdplan.config import OrcaConfig
from crowdplan.policies.base import Observation, PolicyOutput
from crowdplan.sim.geometry import preferred_velocity
from crowdplan.sim.kinematics import limit_turn
from crowdplan.sim.orca import one_step_velocities


class OrcaPolicy:
    """ORCA robot policy.

    Args:
        cfg: ORCA parameters; ``robot_safety_space_m`` inflates every agent's radius in the robot's ORCA.
    """

    name = "orca"

    def __init__(self, cfg: OrcaConfig | None = None) -> None:
        self.cfg = cfg or OrcaConfig()

    def act(self, obs: Observation, rng: np.random.Generator | None = None) -> PolicyOutput:
        robot, humans = obs.robot, obs.humans
        b = robot.shape[0]
        pref = preferred_velocity(robot[:, T.R_PX : T.R_PY + 1], robot[:, T.R_GX : T.R_GY + 1], robot[:, T.R_VPREF])
        out = np.zeros((b, 2))
        safety = self.cfg.robot_safety_space_m
        for i in range(b):
            pos = np.concatenate([robot[i : i + 1, T.R_PX : T.R_PY + 1], humans[i, :, T.H_PX : T.H_PY + 1]])
            vel = np.concatenate([robot[i : i + 1, T.R_VX : T.R_VY + 1], humans[i, :, T.H_VX : T.H_VY + 1]])
            # CrowdNav inflates every agent by the safety space, and gives humans the robot's max speed.
            radius = np.concatenate([[robot[i, T.R_RADIUS]], humans[i, :, T.H_RADIUS]]) + safety
            speed = np.full(len(pos), robot[i, T.R_VPREF])
            prefs = np.concatenate([pref[i : i + 1], humans[i, :, T.H_VX : T.H_VY + 1]])
            out[i] = one_step_velocities(self.cfg, obs.time_step_s, pos, vel, radius, speed, prefs, 0)
        # RVO2's fallback linear program can exceed the max speed slightly when infeasible.
        speed = np.linalg.norm(out, axis=1)
        vmax = robot[:, T.R_VPREF]
        out *= np.where(speed > vmax, vmax / np.maximum(speed, 1e-12), 1.0)[:, None]
        out = limit_turn(out, robot[:, T.R_THETA], obs.max_turn_rad)  # a unicycle turns toward ORCA's velocity
        return PolicyOutput(velocities=out, action_index=np.full(b, -1))
