import numpy as np

from crowdplan.config import load_config
from crowdplan.evaluation.metrics import summarize
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.rollout import cases_for, run_episodes


def test_orca_visible_succeeds_on_a_few_cases():
    cfg = load_config()
    recs = run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 10), np.random.default_rng(0))
    assert summarize(recs, cfg.reward, 0.2)["success_rate"] >= 0.9
