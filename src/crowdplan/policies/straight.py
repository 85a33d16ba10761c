"""A sanity baseline that ignores the crowd: head straight for the goal at v_pref.

It shows how much of a scene's difficulty the humans absorb. With a visible
robot, ORCA humans step aside for anything that holds a steady course, so this
policy does well there; with an invisible robot it collides most of the time.
"""

from __future__ import annotations

import numpy as np

from crowdplan import types as T
from crowdplan.policies.base import Observation, PolicyOutput
from crowdplan.sim.geometry import preferred_velocity
from crowdplan.sim.kinematics import limit_turn


class StraightLinePolicy:
    """Velocity toward the goal at v_pref (slowing inside the last metre, like ORCA's preference)."""

    name = "straight"

    def act(self, obs: Observation, rng: np.random.Generator | None = None) -> PolicyOutput:
        r = obs.robot
        vel = preferred_velocity(r[:, [T.R_PX, T.R_PY]], r[:, [T.R_GX, T.R_GY]], r[:, T.R_VPREF])
        vel = limit_turn(vel, r[:, T.R_THETA], obs.max_turn_rad)
        return PolicyOutput(velocities=vel, action_index=np.full(r.shape[0], -1))
