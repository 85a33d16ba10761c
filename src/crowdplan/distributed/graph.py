"""A sweep as a list of tasks with dependencies, and the folder layout they write.

Layout under the sweep folder (a path every node can read and write)::

    sweep.toml, sweep.json               the sweep file as given, the driver's state
    <variant>/seed<k>/config.toml        the resolved config of that seed
    <variant>/seed<k>/dvl|a2cmp|a2cmp_noil   training run folders (one writer each)
    <variant>/seed<k>/eval/              shards/, summary.json, episodes_<policy>.csv (records_<policy>.npz)
    <variant>/seed<k>/report.html        with a [report] table, as crowdplan reproduce writes it
    <variant>/seed<k>/tasks/<task>.json  attempts, host and process of each task
    results.json, results.md             the aggregate tables
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from crowdplan.config.loader import to_toml
from crowdplan.distributed.spec import POLICY_STAGE, SweepSpec
from crowdplan.evaluation.shards import shard_ranges

# Evaluated name -> (registry policy, mode).
POLICY_BUILD = {
    "orca": ("orca", "greedy"),
    "straight": ("straight", "greedy"),
    "dvl": ("dvl", "greedy"),
    "a2cmp": ("a2cmp", "greedy"),
    "a2cmp_sampled": ("a2cmp", "sample"),
    "a2cmp_noil": ("a2cmp", "greedy"),
}
RECORDS_KEPT = 100  # with a report: the episodes of the first cases are saved, as crowdplan reproduce does


@dataclass(frozen=True)
class Node:
    """One task: a stable id (also its key in sweep.json), its kind, payload and the ids it waits for."""

    id: str
    kind: str
    payload: dict
    deps: tuple[str, ...] = ()


def build_graph(spec: SweepSpec, root: Path) -> list[Node]:
    """Every task of the sweep, each after the tasks it depends on."""
    nodes: list[Node] = []
    merges: list[str] = []
    for variant in spec.variants():
        for seed in spec.seeds:
            run_root = root / spec.variant_dir(variant) / f"seed{seed}"
            prefix = str(Path(spec.variant_dir(variant)) / f"seed{seed}")
            base_toml = to_toml(spec.run_config(variant, seed))
            trained: dict[str, str] = {}
            for stage in spec.stages():
                cfg_toml = to_toml(spec.run_config(variant, seed, stage))
                node = Node(
                    f"{prefix}/train_{stage}",
                    "train",
                    {
                        "algo": "dvl" if stage == "dvl" else "a2cmp",
                        "run_dir": str(run_root / stage),
                        "config_toml": cfg_toml,
                        "note": str(run_root / "tasks" / f"train_{stage}.json"),
                    },
                    (trained["dvl"],) if stage == "a2cmp" else (),
                )
                nodes.append(node)
                trained[stage] = node.id
            shard_ids = []
            for label in spec.policies:
                trained_by = POLICY_STAGE[label]  # the training stage whose model it loads; None: none
                name, mode = POLICY_BUILD[label]
                # a sampling policy draws from one generator across cases: one shard (evaluation/shards.py)
                ranges = shard_ranges(0, spec.episodes, 1 if mode == "sample" else spec.shards)
                for start, count in ranges:
                    node = Node(
                        f"{prefix}/eval_{label}_{start}-{start + count - 1}",
                        "eval_shard",
                        {
                            "label": label,
                            "policy": name,
                            "mode": mode,
                            "model": str(run_root / trained_by) if trained_by else None,
                            "config_toml": base_toml,
                            "phase": spec.phase,
                            "start": start,
                            "count": count,
                            "out": str(run_root / "eval" / "shards" / f"{label}_{start}.json"),
                            "records": spec.report is not None and start < RECORDS_KEPT,
                            "records_kept": RECORDS_KEPT,
                        },
                        (trained[trained_by],) if trained_by else (),
                    )
                    nodes.append(node)
                    shard_ids.append(node.id)
            merge = Node(
                f"{prefix}/merge",
                "merge",
                {
                    "eval_dir": str(run_root / "eval"),
                    "labels": list(spec.policies),
                    "phase": spec.phase,
                    "episodes": spec.episodes,
                    "config_toml": base_toml,
                },
                tuple(shard_ids),
            )
            nodes.append(merge)
            merges.append(merge.id)
            if spec.report is not None:
                animations, frames = spec.report
                payload = {"run_root": str(run_root), "animations": animations, "max_frames": frames}
                nodes.append(Node(f"{prefix}/report", "report", payload, (merge.id,)))
    summaries = str(spec.summaries) if spec.summaries else None
    payload = {"root": str(root), "summaries": summaries, "command": f"crowdplan sweep {spec.source}"}
    nodes.append(Node("aggregate", "aggregate", payload, tuple(merges)))
    return nodes


def write_run_configs(spec: SweepSpec, root: Path) -> None:
    """Each seed's resolved config beside its runs, for people and for ``crowdplan evaluate --config``."""
    for variant in spec.variants():
        for seed in spec.seeds:
            folder = root / spec.variant_dir(variant) / f"seed{seed}"
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "config.toml").write_text(to_toml(spec.run_config(variant, seed)))
