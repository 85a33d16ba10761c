"""How often a uniformly random policy ends at the goal under each training distribution.

The issue's hypothesis for learning from scratch: §IV.B's disc distribution has short
episodes that even a near-random policy finishes, giving the replay memory successes.
This measures it: a uniform choice among the 81 actions on training cases.

    python benchmarks/random_policy_outcomes.py --episodes 300
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from crowdplan.config import load_config
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.exploration import EpsilonGreedy
from crowdplan.policies.straight import StraightLinePolicy
from crowdplan.rollout import cases_for, run_episodes


def outcomes(distribution: str, episodes: int, seed: int = 0) -> dict[str, float]:
    cfg = load_config(overrides=[f"sim.train_positions={distribution}"])
    policy = EpsilonGreedy(StraightLinePolicy(), ActionSet(cfg.actions, cfg.sim), epsilon=1.0)
    recs = run_episodes(cfg, policy, cases_for("train", episodes, seed=seed), np.random.default_rng(seed), 25)
    names = [r.outcome.name.lower() for r in recs]
    return {f"{o}_rate": names.count(o) / episodes for o in ("success", "collision", "timeout")}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--episodes", type=int, default=300)
    args = p.parse_args(argv)
    rows = {d: outcomes(d, args.episodes) for d in ("circle", "disc")}
    print(json.dumps({"episodes": args.episodes, **rows}))
    return rows


if __name__ == "__main__":
    main()
