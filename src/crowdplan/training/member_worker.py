"""The last members of DVL's ensemble step in a second process while this one steps the first.

Why: the minibatch steps are most of a DVL episode's time, bound by arithmetic, and the members
are independent within an episode: each steps on its own minibatches, whose rows and TD targets
are drawn before any step (the target network changes only at a sync). So the trainer draws an
episode's minibatches in Algorithm 1's order, sends the last members' rows to the worker with
those members' weights and momentum, steps the first members meanwhile, and writes the worker's
arrays back. The worker runs the same arithmetic on the same arrays, so the weights and losses
are bit for bit those of one process (tests/training/test_member_worker.py). The worker is a
fresh interpreter (spawned, one BLAS thread) that ends with its parent however the parent ends.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from crowdplan.errors import CrowdplanError
from crowdplan.policies.ensemble_value import EnsembleMLP
from crowdplan.processes import die_with_parent
from crowdplan.training.common import flushing_denormals

Arrays = list[np.ndarray]


def _start_worker(parent_pid: int) -> None:
    from threadpoolctl import threadpool_limits

    die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    threadpool_limits(1)


def sgd_steps(net: EnsembleMLP, x: np.ndarray, y: np.ndarray, lr: float, momentum: float) -> list[list[float]]:
    """``len(x)`` SGD steps, step i on rows ``x[i]`` (K, B, d) toward ``y[i]`` (K, B); each step's member losses."""
    out = []
    for xi, yi in zip(x, y, strict=True):
        with flushing_denormals():  # as DVLTrainer.optimise steps
            net.sgd_mse_step(xi, yi, lr, momentum)
        out.append(net.member_sq)
    return out


def _run(job: tuple[Arrays, Arrays, np.ndarray, np.ndarray, float, float]):
    params, buffers, x, y, lr, momentum = job
    net = EnsembleMLP.on_arrays(params, buffers)
    losses = sgd_steps(net, x, y, lr, momentum)
    return net.parameters(), net._momentum, losses


class MemberWorker:
    """A process that steps members ``first..`` of an ensemble on the rows it is sent."""

    def __init__(self, first: int) -> None:
        self.first = first
        ctx = multiprocessing.get_context("spawn")
        self.pool: ProcessPoolExecutor | None = ProcessPoolExecutor(
            1, mp_context=ctx, initializer=_start_worker, initargs=(os.getpid(),)
        )

    def start(self, model: EnsembleMLP, x: np.ndarray, y: np.ndarray, lr: float, momentum: float) -> Future:
        """Send the members' weights, momentum and rows ``x`` (n, K - first, B, d) and targets; returns at once."""
        assert self.pool is not None and model._momentum is not None, "members_view made the momentum"
        f = self.first
        params = [p[f:] for p in model.parameters()]
        buffers = [b[f:] for b in model._momentum]
        return self.pool.submit(_run, (params, buffers, x, y, lr, momentum))

    def finish(self, model: EnsembleMLP, job: Future) -> list[list[float]]:
        """Wait for the steps, write the members' new weights and momentum into ``model``; their losses."""
        try:
            params, buffers, losses = job.result()
        except BrokenProcessPool:
            raise CrowdplanError(
                "the process training DVL's ensemble members died (out of memory, or killed); "
                "resume the run with --workers 1"
            ) from None
        assert model._momentum is not None
        for p, q in zip([*model.parameters(), *model._momentum], [*params, *buffers], strict=True):
            p[self.first :] = q
        return losses

    def close(self) -> None:
        """End the worker (a running job is waited for: well under a second)."""
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None
