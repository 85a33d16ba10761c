"""The quick pipeline's training stages complete for every seed (seed 1 and 3 once failed in A2CMP imitation)."""

from importlib import resources

import pytest

from crowdplan.config import load_config
from crowdplan.pipeline import Pipeline, run_status
from crowdplan.training.checkpoint import load_checkpoint

QUICK = resources.files("crowdplan") / "configs" / "quick.toml"


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 3, *(pytest.param(s, marks=pytest.mark.long) for s in (0, 2, 4))])
def test_quick_training_stages_complete_for_every_seed(tmp_path, seed):
    pipe = Pipeline(load_config(QUICK, [f"seed={seed}"]), tmp_path / "q", episodes=1, progress=False, parallel=False)
    pipe._stage_evaluate = pipe._stage_figures = pipe._stage_report = lambda: None
    pipe.run()
    for run in ("dvl", "a2cmp", "a2cmp_noil"):
        assert run_status(tmp_path / "q" / run) == "done"
    _, meta = load_checkpoint(tmp_path / "q" / "a2cmp" / "checkpoints" / "last.safetensors")
    assert meta["il_summary"]["demonstrations"] > 0
