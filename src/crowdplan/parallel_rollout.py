"""Chunks of episodes run to their ends on several processes, returned in case order.

Why: a deterministic policy's episodes are independent, and a chunk of cases stepped side by
side to its end gives the same records in any process, so a machine's spare cores can share
the work without changing a result. The workers are fresh interpreters (spawned: no inherited
BLAS or torch threads, no torch import), each with one BLAS thread, and they end with their
parent however it ends.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from crowdplan.config import Config
from crowdplan.errors import CrowdplanError
from crowdplan.policies.base import Policy
from crowdplan.processes import die_with_parent
from crowdplan.rollout import Case, EpisodeRecord, run_episodes

_POLICY: Policy | None = None  # a worker's own copy of the policy


def _start_worker(policy: Policy, parent_pid: int) -> None:
    from threadpoolctl import threadpool_limits

    global _POLICY
    die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    threadpool_limits(1)
    _POLICY = policy


def _run_chunk(work: tuple[Config, list[Case]]) -> list[EpisodeRecord]:
    assert _POLICY is not None, "set by _start_worker"
    cfg, chunk = work
    return run_episodes(cfg, _POLICY, chunk, np.random.default_rng(0), batch_size=len(chunk))


def run_chunks(
    cfg: Config,
    policy: Policy,
    chunks: list[list[Case]],
    workers: int,
    on_chunk: Callable[[list[EpisodeRecord]], None] | None = None,
) -> list[EpisodeRecord]:
    """Each chunk's episodes side by side to their ends, on ``workers`` processes; the records in order.

    ``policy`` must decide without drawing from its generator (a worker's is its own),
    as greedy DVL and ORCA do; ``on_chunk`` sees each chunk's records as they arrive, in order.
    """
    ctx = multiprocessing.get_context("spawn")
    recs: list[EpisodeRecord] = []
    n = min(workers, len(chunks))
    pool = ProcessPoolExecutor(n, mp_context=ctx, initializer=_start_worker, initargs=(policy, os.getpid()))
    try:
        for part in pool.map(_run_chunk, [(cfg, chunk) for chunk in chunks]):
            recs += part
            if on_chunk is not None:
                on_chunk(part)
    except BrokenProcessPool:
        raise CrowdplanError(
            "a worker process died while running episodes (out of memory, or killed); rerun with --workers 1"
        ) from None
    finally:  # on an error or Ctrl-C, wait only for the chunks already running (a second or two each)
        pool.shutdown(wait=True, cancel_futures=True)
    return recs
