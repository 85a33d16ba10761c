"""Sharded evaluation: the cases of one evaluation split into contiguous ranges, run apart, merged.

Case ``i`` of a phase is the same crowd wherever it runs (``case_rng(phase, i)``), and a
greedy policy draws nothing from the policy generator, so the merged rows and records of
any split equal those of one process running every case in order. A sampling policy draws
from one generator across all cases, so a shard could not know its generator's state:
sharding it is refused rather than giving results that silently differ.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from crowdplan.config import Config
from crowdplan.errors import CrowdplanError
from crowdplan.evaluation.metrics import episode_row, summarize_rows
from crowdplan.evaluation.runner import evaluate
from crowdplan.rollout import EpisodeRecord


class ShardError(CrowdplanError):
    """An evaluation cannot be split as asked."""


@dataclass(frozen=True)
class PolicySpec:
    """How to build a policy anywhere (a worker builds its own copy): name, model, mode, nearest-n, shield."""

    name: str
    model: str | None = None
    mode: str = "greedy"
    nearest: bool = False
    shield: bool = False

    def build(self, cfg: Config):
        from crowdplan.policies.registry import make_policy

        crowd = "nearest" if self.nearest else "exact"
        return make_policy(self.name, cfg, self.model, mode=self.mode, crowd=crowd, shield=self.shield)

    def portable(self) -> PolicySpec:
        """The same spec with its files (model, plug-in file, SB3 zip) as absolute paths: a worker's
        working directory need not be this one."""
        from crowdplan.policies.plugins import SB3_PREFIX

        model, name = self.model, self.name
        if model is not None and Path(model).exists():
            model = str(Path(model).resolve())
        if name.startswith(SB3_PREFIX) and Path(name[len(SB3_PREFIX) :]).exists():
            name = SB3_PREFIX + str(Path(name[len(SB3_PREFIX) :]).resolve())
        elif ":" in name:
            module, _, factory = name.rpartition(":")
            if module.endswith(".py") and Path(module).is_file():
                name = f"{Path(module).resolve()}:{factory}"
        return replace(self, name=name, model=model)


@dataclass(frozen=True)
class ShardResult:
    """One case range's per-episode rows and decision timing; records only when asked for."""

    start: int
    rows: list[dict]
    decision_time_s: float
    decisions: int
    records: list[EpisodeRecord] | None = None


def shard_ranges(start: int, count: int, shards: int) -> list[tuple[int, int]]:
    """``shards`` contiguous ``(start, count)`` ranges covering cases ``start..start+count-1``, sizes within one."""
    if start < 0:
        raise ShardError(f"--start must be 0 or more, got {start}")
    if count < 1:
        raise ShardError(f"an evaluation needs at least one case, got {count}")
    if shards < 1:
        raise ShardError(f"--workers must be 1 or more, got {shards}")
    shards = min(shards, count)
    base, extra = divmod(count, shards)
    out, at = [], start
    for k in range(shards):
        size = base + (1 if k < extra else 0)
        out.append((at, size))
        at += size
    return out


def check_shardable(spec: PolicySpec, start: int, shards: int) -> None:
    """Refuse a split that could not reproduce the single-process run (see the module docstring)."""
    if spec.mode == "sample" and (start > 0 or shards > 1):
        raise ShardError(
            "a sampling policy draws from one generator across all cases, so it cannot be split; "
            "evaluate it with --workers 1 and without --start"
        )


def run_shard(
    cfg: Config,
    spec: PolicySpec,
    phase: str,
    start: int,
    count: int,
    batch_size: int = 1,
    keep_records: bool = False,
) -> ShardResult:
    """Evaluate cases ``start..start+count-1`` with a freshly built policy."""
    result = evaluate(cfg, spec.build(cfg), count, phase, batch_size=batch_size, start=start)
    rows = [episode_row(r, cfg.reward, cfg.sim.discomfort_dist_m) for r in result.records]
    stats = result.stats
    assert stats is not None, "evaluate() always returns its decision timing"
    return ShardResult(start, rows, stats.decision_time_s, stats.decisions, result.records if keep_records else None)


def merge_shards(shards: list[ShardResult], phase: str) -> tuple[dict, list[dict], list[EpisodeRecord]]:
    """(summary, rows, records) of the whole range; the shards must tile it without gaps or overlaps."""
    ordered = sorted(shards, key=lambda s: s.start)
    for prev, nxt in zip(ordered, ordered[1:], strict=False):
        if prev.start + len(prev.rows) != nxt.start:
            raise ShardError(
                f"evaluation shards do not tile one case range: a shard ends at case {prev.start + len(prev.rows)} "
                f"but the next starts at {nxt.start}"
            )
    rows = [row for s in ordered for row in s.rows]
    records = [rec for s in ordered for rec in (s.records or [])]
    summary = summarize_rows(rows)
    decisions = sum(s.decisions for s in ordered)
    summary["decision_time_ms"] = sum(s.decision_time_s for s in ordered) / max(decisions, 1) * 1e3
    summary["phase"] = phase
    return summary, rows, records
