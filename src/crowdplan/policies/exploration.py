"""Exploration wrappers; the schedule (epsilon) is owned by the trainer and passed in."""

from __future__ import annotations

import numpy as np

from crowdplan.envs.actions import ActionSet
from crowdplan.policies.base import ActionValuePolicy, Observation, PolicyOutput


class EpsilonGreedy:
    """With probability epsilon take a uniformly random discrete action, else the wrapped policy's.

    A random index means what it means to the wrapped policy (its ``index_velocity``,
    e.g. goal-frame headings), so recorded action indices stay in one frame.
    """

    def __init__(self, policy: ActionValuePolicy, actions: ActionSet, epsilon: float) -> None:
        self.policy = policy
        self.actions = actions
        self.epsilon = float(epsilon)
        self.name = f"{policy.name}+eps"

    def act(self, obs: Observation, rng: np.random.Generator) -> PolicyOutput:
        out = self.policy.act(obs, rng)
        explore = rng.random(obs.batch_size) < self.epsilon
        out.extras["explored"] = explore
        if explore.any():
            idx = out.action_index.copy()
            idx[explore] = rng.integers(0, self.actions.n, size=int(explore.sum()))
            out = PolicyOutput(self.policy.index_velocity(idx, obs.robot), idx, out.extras)
        return out
