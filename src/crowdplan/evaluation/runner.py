"""The indexed test-case runner behind ``crowdplan evaluate``."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crowdplan.config import Config
from crowdplan.errors import CrowdplanError
from crowdplan.evaluation.metrics import episode_row, summarize
from crowdplan.policies.base import Policy
from crowdplan.rollout import EpisodeRecord, RolloutStats, cases_for, run_episodes
from crowdplan.threads import single_threaded


@dataclass
class EvaluationResult:
    policy: str
    summary: dict
    records: list[EpisodeRecord]
    stats: RolloutStats | None = None  # decision timing, so shards can be merged


def evaluate(
    cfg: Config,
    policy: Policy,
    episodes: int | None = None,
    phase: str | None = None,
    batch_size: int = 1,
    seed: int = 0,
    progress: bool = False,
    start: int = 0,
) -> EvaluationResult:
    """Run cases ``start..start+episodes-1`` of a phase (test by default) and summarise them.

    Case ``i`` of the test phase is the same crowd for every policy. The decision
    time is wall-clock time inside ``policy.act`` per robot decision; with
    ``batch_size=1`` it is the per-step latency a robot would see.
    """
    n = episodes if episodes is not None else cfg.eval.episodes
    phase = phase or cfg.eval.phase
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise CrowdplanError(f"episodes must be a positive integer, got {n!r}")
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise CrowdplanError(f"batch_size must be a positive integer, got {batch_size!r}")
    stats = RolloutStats()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, desc=f"evaluate {policy.name}", unit="ep", leave=False)
    try:
        with single_threaded():  # the library is as fast as the CLI (crowdplan/threads.py)
            records = run_episodes(
                cfg,
                policy,
                cases_for(phase, n, start),
                np.random.default_rng(np.random.SeedSequence([7, seed])),
                batch_size=batch_size,
                on_episode=(lambda _rec: bar.update(1)) if bar is not None else None,
                stats=stats,
            )
    finally:
        if bar is not None:
            bar.close()
    summary = summarize(records, cfg.reward, cfg.sim.discomfort_dist_m)
    summary["decision_time_ms"] = stats.seconds_per_decision * 1e3
    summary["phase"] = phase
    return EvaluationResult(policy.name, summary, records, stats)


def strict_json(value):
    """``value`` with every NaN or infinity replaced by None, so ``json.dumps`` writes strict JSON (``null``)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    return value


def write_episode_csv(result: EvaluationResult, cfg: Config, path: str | Path) -> None:
    """One row per episode: case, outcome, time, return, minimum separation, path length."""
    rows = [episode_row(r, cfg.reward, cfg.sim.discomfort_dist_m) for r in result.records]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["case"])
        writer.writeheader()
        writer.writerows(rows)
