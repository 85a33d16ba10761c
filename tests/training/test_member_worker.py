"""DVL's ensemble members stepped in a second process: the same weights, momentum and losses as one process."""

import json

import numpy as np
import pytest

from crowdplan.config import load_config
from crowdplan.errors import CrowdplanError
from crowdplan.policies.ensemble_value import EnsembleMLP, member_mean
from crowdplan.training.dvl import DVLTrainer
from crowdplan.training.member_worker import MemberWorker, sgd_steps

DVL_TINY = [
    "dvl.il_episodes=12",
    "dvl.il_epochs=2",
    "dvl.rl_episodes=8",
    "dvl.batches_per_episode=3",
    "dvl.validation_every=4",
    "dvl.validation_cases=3",
    "dvl.checkpoint_every=4",
    "dvl.memory_capacity=2000",
]


def _rows(rng, n, k, b, d):
    return rng.normal(size=(n, k, b, d)).astype(np.float32), rng.normal(size=(n, k, b)).astype(np.float32)


def test_a_members_view_steps_exactly_those_members_of_the_whole_ensemble():
    rng = np.random.default_rng(0)
    whole = EnsembleMLP(7, (6, 5), 3, np.random.default_rng(1))
    split = EnsembleMLP(7, (6, 5), 3, np.random.default_rng(1))
    x, y = _rows(rng, 4, 3, 9, 7)
    losses = [whole.sgd_mse_step(xi, yi, 0.01, 0.9) for xi, yi in zip(x, y, strict=True)]
    first = sgd_steps(split.members_view(0, 2), x[:, :2], y[:, :2], 0.01, 0.9)
    rest = sgd_steps(split.members_view(2, 3), x[:, 2:], y[:, 2:], 0.01, 0.9)
    assert [member_mean(a + b, 9) for a, b in zip(first, rest, strict=True)] == losses
    for p, q in zip([*whole.parameters(), *whole._momentum], [*split.parameters(), *split._momentum], strict=True):
        np.testing.assert_array_equal(p, q)
    # on_arrays wraps arrays without copying them, as the worker relies on.
    wrapped = EnsembleMLP.on_arrays(split.parameters(), split._momentum)
    assert (wrapped.members, wrapped.input_dim, wrapped.hidden_sizes) == (3, 7, (6, 5))
    assert all(a is b for a, b in zip(wrapped.parameters(), split.parameters(), strict=True))


def test_the_worker_process_steps_its_members_as_this_process_would():
    rng = np.random.default_rng(2)
    here = EnsembleMLP(7, (6, 5), 3, np.random.default_rng(3))
    there = EnsembleMLP(7, (6, 5), 3, np.random.default_rng(3))
    x, y = _rows(rng, 5, 3, 9, 7)
    for xi, yi in zip(x, y, strict=True):
        here.sgd_mse_step(xi, yi, 0.01, 0.9)
    there.members_view(0, 3)  # momentum buffers, as the trainer makes them before a first job
    worker = MemberWorker(first=1)
    try:
        job = worker.start(there, x[:, 1:], y[:, 1:], 0.01, 0.9)
        sgd_steps(there.members_view(0, 1), x[:, :1], y[:, :1], 0.01, 0.9)
        worker.finish(there, job)
    finally:
        worker.close()
    for p, q in zip([*here.parameters(), *here._momentum], [*there.parameters(), *there._momentum], strict=True):
        np.testing.assert_array_equal(p, q)


@pytest.mark.parametrize("mirror", ["off", "train"])
def test_dvl_with_two_workers_trains_the_same_run_as_one(tmp_path, mirror):
    cfg = load_config(overrides=[*DVL_TINY, "dvl.ensemble=3", f"dvl.mirror={mirror}"])
    runs = {}
    for workers in (1, 2):
        trainer = DVLTrainer(cfg, tmp_path / f"w{workers}", progress=False, workers=workers)
        trainer.train()
        assert trainer.members_worker is None  # ended with the run
        runs[workers] = trainer
    for name in ("metrics.jsonl", "validation.jsonl"):
        assert (tmp_path / "w1" / name).read_text() == (tmp_path / "w2" / name).read_text()
    one, two = runs[1].model, runs[2].model
    for p, q in zip([*one.parameters(), *one._momentum], [*two.parameters(), *two._momentum], strict=True):
        np.testing.assert_array_equal(p, q)
    rows = [json.loads(line) for line in (tmp_path / "w2" / "metrics.jsonl").read_text().splitlines()]
    assert len(rows) == 8 and all(np.isfinite(r["losses/value"]) for r in rows)
    assert runs[2].optimise(0) == runs[1].optimise(0) == 0.0  # dvl.batches_per_episode = 0: no step
    runs[2].release()


def test_a_single_network_has_no_members_to_split(tmp_path):
    cfg = load_config(overrides=[*DVL_TINY, "dvl.ensemble=1", "dvl.rl_episodes=1"])
    trainer = DVLTrainer(cfg, tmp_path / "one", progress=False, workers=2)
    trainer.imitation()
    assert trainer._member_worker() is None  # no process is started
    trainer.train()


def test_a_worker_that_dies_is_a_one_line_error(tmp_path):
    import os
    import signal

    net = EnsembleMLP(7, (6, 5), 2, np.random.default_rng(3))
    net.members_view(0, 2)
    x, y = _rows(np.random.default_rng(4), 2, 2, 9, 7)
    worker = MemberWorker(first=1)
    try:
        worker.finish(net, worker.start(net, x[:, 1:], y[:, 1:], 0.01, 0.9))  # the process is up
        (pid,) = worker.pool._processes  # type: ignore[union-attr]
        os.kill(pid, signal.SIGKILL)
        with pytest.raises(CrowdplanError, match="--workers 1"):
            worker.finish(net, worker.start(net, x[:, 1:], y[:, 1:], 0.01, 0.9))
    finally:
        worker.close()
