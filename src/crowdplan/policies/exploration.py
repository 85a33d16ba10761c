"""Exploration wrappers; the schedule (epsilon) is owned by the trainer and passed in."""

from __future__ import annotations

import numpy as np

from crowdplan import types as T
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.base import Observation, Policy, PolicyOutput


class EpsilonGreedy:
    """With probability epsilon take a uniformly random discrete action, else the wrapped policy's."""

    def __init__(self, policy: Policy, actions: ActionSet, epsilon: float) -> None:
        self.policy = policy
        self.actions = actions
        self.epsilon = float(epsilon)
        self.name = f"{policy.name}+eps"

    def act(self, obs: Observation, rng: np.random.Generator) -> PolicyOutput:
        out = self.policy.act(obs, rng)
        explore = rng.random(obs.batch_size) < self.epsilon
        if explore.any():
            idx = out.action_index.copy()
            idx[explore] = rng.integers(0, self.actions.n, size=int(explore.sum()))
            out = PolicyOutput(self.actions.to_velocity(idx, obs.robot[:, T.R_VPREF]), idx, out.extras)
        return out
