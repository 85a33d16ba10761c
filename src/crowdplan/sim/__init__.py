"""Simulator core: numpy and RVO2 only (no torch, gymnasium or matplotlib)."""

from crowdplan.sim.state import CrowdState, EpisodeSpec, StepEvents
from crowdplan.sim.world import CrowdWorld

__all__ = ["CrowdState", "CrowdWorld", "EpisodeSpec", "StepEvents"]
