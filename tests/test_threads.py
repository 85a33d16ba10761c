"""crowdplan.threads: library entry points run single-threaded and restore the caller's settings."""

import torch
from threadpoolctl import threadpool_info

from crowdplan.config import load_config
from crowdplan.threads import single_threaded


def _blas_threads() -> set[int]:
    return {pool["num_threads"] for pool in threadpool_info()}


def test_single_threaded_limits_and_restores_torch_and_blas():
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        with single_threaded():
            assert torch.get_num_threads() == 1
            assert _blas_threads() <= {1}
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


def test_evaluate_runs_single_threaded_when_called_from_python(monkeypatch):
    import crowdplan.evaluation.runner as runner
    from crowdplan.policies.orca import OrcaPolicy

    seen = []
    real = runner.run_episodes

    def spy(*args, **kwargs):
        seen.append((torch.get_num_threads(), _blas_threads()))
        return real(*args, **kwargs)

    monkeypatch.setattr(runner, "run_episodes", spy)
    cfg = load_config(None, ["sim.n_humans=1"])
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        runner.evaluate(cfg, OrcaPolicy(cfg.orca), episodes=1)
    finally:
        after = torch.get_num_threads()
        torch.set_num_threads(before)
    assert seen == [(1, seen[0][1])] and seen[0][1] <= {1}
    assert after == 2  # the caller's setting is back


def test_evaluate_refuses_zero_episodes_and_batches():
    import pytest

    from crowdplan.errors import CrowdplanError
    from crowdplan.evaluation.runner import evaluate
    from crowdplan.policies.orca import OrcaPolicy

    cfg = load_config()
    for kwargs in ({"episodes": 0}, {"episodes": -5}, {"episodes": 1, "batch_size": 0}, {"episodes": 2.5}):
        with pytest.raises(CrowdplanError, match="must be a positive integer"):
            evaluate(cfg, OrcaPolicy(cfg.orca), **kwargs)
