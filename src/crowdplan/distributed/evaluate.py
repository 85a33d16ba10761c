"""``crowdplan evaluate --workers N --start S``: one evaluation's case range split across Ray workers.

Each worker builds its own policy from a :class:`~crowdplan.evaluation.shards.PolicySpec`
(the model path must be readable there) and sends back per-episode rows, plus the
episode records only when the caller writes them out.
"""

from __future__ import annotations

from crowdplan.config import Config
from crowdplan.distributed.ray_env import limit_threads, ray_session
from crowdplan.evaluation.runner import EvaluationResult, evaluate
from crowdplan.evaluation.shards import PolicySpec, ShardResult, check_shardable, merge_shards, run_shard, shard_ranges
from crowdplan.rollout import RolloutStats


def _shard(cfg: Config, spec: PolicySpec, phase: str, start: int, count: int, batch: int, keep: bool) -> ShardResult:
    limit_threads()
    return run_shard(cfg, spec, phase, start, count, batch, keep_records=keep)


def evaluate_cases(
    cfg: Config,
    spec: PolicySpec,
    episodes: int | None = None,
    phase: str | None = None,
    start: int = 0,
    workers: int = 1,
    batch_size: int = 1,
    progress: bool = False,
    keep_records: bool = True,
) -> EvaluationResult:
    """Cases ``start..start+episodes-1``; with ``workers > 1`` as that many shards on Ray, merged in case order."""
    n = episodes if episodes is not None else cfg.eval.episodes
    phase = phase or cfg.eval.phase
    ranges = shard_ranges(start, n, workers)
    check_shardable(spec, start, len(ranges))
    policy = spec.build(cfg)  # here first: a wrong model is a one-line error before any worker starts
    if len(ranges) == 1:
        return evaluate(cfg, policy, n, phase, batch_size=batch_size, progress=progress, start=start)
    spec = spec.portable()  # workers need not share this working directory
    with ray_session(num_cpus=len(ranges)) as ray:
        remote = ray.remote(_shard).options(num_cpus=1)
        shards = ray.get([remote.remote(cfg, spec, phase, s, c, batch_size, keep_records) for s, c in ranges])
    summary, _rows, records = merge_shards(shards, phase)
    stats = RolloutStats(sum(s.decision_time_s for s in shards), sum(s.decisions for s in shards))
    return EvaluationResult(policy.name, summary, records, stats)
