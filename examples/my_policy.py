"""A plug-in policy: head for the goal, slowing down near people (holonomic robot).

crowdplan evaluate --policy examples/my_policy.py:make --episodes 20
"""

import numpy as np

from crowdplan.policies import Observation, PolicyOutput
from crowdplan.types import H_PX, H_PY, R_GX, R_GY, R_PX, R_PY, R_VPREF


class Cautious:
    name = "cautious"

    def act(self, obs: Observation, rng: np.random.Generator) -> PolicyOutput:
        pos = obs.robot[:, [R_PX, R_PY]]
        to_goal = obs.robot[:, [R_GX, R_GY]] - pos
        dist = np.linalg.norm(to_goal, axis=1, keepdims=True)
        nearest = np.linalg.norm(obs.humans[..., [H_PX, H_PY]] - pos[:, None], axis=-1).min(1, initial=np.inf)
        speed = obs.robot[:, R_VPREF] * np.clip(nearest - 0.6, 0.2, 1.0)  # slower within 1.6 m of a centre
        vel = to_goal / np.maximum(dist, 1e-9) * np.minimum(speed[:, None], dist)
        return PolicyOutput(velocities=vel, action_index=np.full(obs.batch_size, -1))


def make(cfg):
    """crowdplan calls this with the run's Config (and the --model path, if given, as a second argument)."""
    return Cautious()
