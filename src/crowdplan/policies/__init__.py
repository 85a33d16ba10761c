"""Robot policies. A policy maps observations to velocities; it never holds the env."""

from crowdplan.policies.base import Observation, Policy, PolicyOutput

__all__ = ["Observation", "Policy", "PolicyOutput"]
