"""Pieces both trainers share: transitions from records, metrics rows, validation, seeding, progress, FTZ."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
import torch

from crowdplan import allocator
from crowdplan.config import Config
from crowdplan.envs.rewards import step_discount
from crowdplan.errors import CrowdplanError
from crowdplan.evaluation.metrics import discounted_return, summarize
from crowdplan.policies.base import Policy
from crowdplan.rollout import EpisodeRecord, cases_for, run_episodes
from crowdplan.types import R_VPREF, Outcome

# Training case streams: Case("train", i, seed * 16 + STREAM) keeps every stage's episodes disjoint.
STREAMS = {
    "orca_demos": 1,
    "dvl_rl": 2,
    "dvl_demos": 3,
    "a2cmp_rl": 4,
    "a2cmp_noil_rl": 5,
    "validation": 0,
}


class TrainingDiverged(CrowdplanError):
    """A loss became NaN or infinite: the weights have overflowed, so training stops rather than run on."""


def check_finite(losses: dict[str, float], episode: int, fix: str) -> None:
    """Stop at the first episode whose losses are not finite, naming the fix; checkpoints saved before stay."""
    bad = next((k for k, v in losses.items() if not math.isfinite(v)), None)
    if bad is not None:
        raise TrainingDiverged(
            f"training diverged at episode {episode}: {bad} is {losses[bad]}; the run folder keeps the "
            f"checkpoints saved before it (a --resume repeats the same steps); {fix}"
        )


def stream_seed(seed: int, stream: str) -> int:
    return seed * 16 + STREAMS[stream]


def setup_threads(seed: int) -> None:
    """Small networks run fastest single-threaded (BLAS threads only add contention); seed torch's init.

    Also keeps freed memory in the process (crowdplan/allocator.py): a training step frees and
    allocates the same arrays, and fresh pages cost SARL's step about 500 page faults.
    """
    from threadpoolctl import threadpool_limits

    allocator.keep_freed_memory()
    threadpool_limits(1)
    torch.set_num_threads(1)
    torch.manual_seed(seed)


def qualified(rec: EpisodeRecord) -> bool:
    """Episodes that end at the goal or in a collision (§III.B); timeouts are discarded."""
    return rec.outcome in (Outcome.SUCCESS, Outcome.COLLISION)


def transitions(
    rec: EpisodeRecord, encode: Callable, cfg: Config, states: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """(s, a, r, s', done, discount) arrays of one episode under a state encoding.

    ``states`` (T + 1, d), when given, are the encoded states themselves (what a wrapped
    policy showed its network) and ``encode`` is not called.
    """
    t = rec.steps
    done = np.zeros(t, dtype=np.float32)
    if rec.outcome in (Outcome.SUCCESS, Outcome.COLLISION):
        done[-1] = 1.0
    disc = step_discount(cfg.reward, rec.time_step_s, rec.robot[:-1, R_VPREF]).astype(np.float32)
    if states is None:
        state, next_state = encode(rec.robot[:-1], rec.humans[:-1]), encode(rec.robot[1:], rec.humans[1:])
    else:
        state, next_state = states[:-1], states[1:]
    return {
        "state": state.astype(np.float32),
        "next_state": next_state.astype(np.float32),
        "action": rec.action_index.astype(np.int64),
        "reward": rec.rewards.astype(np.float32),
        "done": done,
        "discount": disc,
    }


def episode_metrics(rec: EpisodeRecord, episode: int, cfg: Config, **extra) -> dict:
    """One metrics.jsonl row (the Figure 4 data)."""
    row = {
        "episode": episode,
        "reward": float(rec.rewards.sum()),
        "return": discounted_return(rec, cfg.reward),
        "outcome": rec.outcome.name.lower(),
        "time_s": rec.time_s,
    }
    row.update(extra)
    return row


def validate(cfg: Config, policy: Policy, n_cases: int) -> dict:
    """Greedy episodes on validation cases 0..n-1 (disjoint from test and training cases)."""
    recs = run_episodes(cfg, policy, cases_for("val", n_cases), np.random.default_rng(0), batch_size=min(n_cases, 25))
    s = summarize(recs, cfg.reward, cfg.sim.discomfort_dist_m)
    return {k: s[k] for k in ("success_rate", "collision_rate", "timeout_rate", "nav_time_s", "mean_return")}


def better(new: dict, old: dict | None) -> bool:
    """Validation ordering for keeping the best model: mean discounted return, then success rate.

    The return is what both algorithms maximise and weighs success, collisions and time
    together; on 100 validation cases success rates of 0.98-1.00 cannot be told apart, so
    ranking by success first picked among good checkpoints by noise (docs/paper-choices.md).
    """
    if old is None:
        return True
    return (new["mean_return"], new["success_rate"]) > (old["mean_return"], old["success_rate"])


def progress_bar(total: int, initial: int, desc: str, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit="ep", disable=not enabled, dynamic_ncols=True)


@contextmanager
def flushing_denormals() -> Iterator[None]:
    """Subnormal floats read and written as zero (the CPU's FTZ/DAZ flags) for the block: the SGD/Adam steps.

    Why: a ReLU unit that is off for every row gives its weights a zero gradient, so their
    momentum (or Adam moment) shrinks by 0.9 a step into subnormal floats, below 1.2e-38, and
    stays there: 4 * 2**-149 times 0.9 rounds back to itself. Arithmetic on subnormals is 5-10x
    slower on x86. Flushed, those entries become 0; a step they could move is below a
    weight's last bit, so the weights come out the same (docs/speed.md). The flags are per
    thread and are cleared afterwards, so acting and evaluation never run with them.
    """
    on = torch.set_flush_denormal(True)
    try:
        yield
    finally:
        if on:
            torch.set_flush_denormal(False)
