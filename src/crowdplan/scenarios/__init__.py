"""Scenarios draw episode set-ups: ``sample(rng, cfg, phase) -> EpisodeSpec``.

Seeds are indexed: case ``i`` of a phase always draws from the same stream, so
"test case 17" is the same crowd for every policy, forever.
"""

from crowdplan.scenarios.base import PHASES, ScenarioError, case_rng, sample_episode

__all__ = ["PHASES", "ScenarioError", "case_rng", "sample_episode"]
