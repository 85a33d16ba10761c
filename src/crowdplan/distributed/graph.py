"""A sweep as a list of tasks with dependencies, and the folder layout they write.

Layout under the sweep folder (a path every node can read and write)::

    sweep.toml, sweep.json               the sweep file as given, the driver's state
    <variant>/seed<k>/config.toml        the resolved config of that seed
    <variant>/seed<k>/<stage>            training run folders (dvl, a2cmp, a2cmp_noil or [[train]]; one writer each)
    <variant>/seed<k>/eval/              shards/, summary.json, episodes_<policy>.csv (records_<policy>.npz)
    <variant>/seed<k>/eval-<setting>/    the same, per [[evaluate.settings]] world (instead of eval/)
    <variant>/seed<k>/report.html        with a [report] table, as crowdplan reproduce writes it
    <variant>/seed<k>/tasks/<task>.json  attempts, host and process of each task
    results.json, results.md             the aggregate tables
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from crowdplan.config.loader import to_toml
from crowdplan.distributed.spec import SweepSpec
from crowdplan.evaluation.shards import shard_ranges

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
            trained: dict[str, str] = {}
            for name in spec.stages():
                stage = spec.stage(name)
                start = str(run_root / stage.init_from) if stage.init_from else ""
                node = Node(
                    f"{prefix}/train_{name}",
                    "train",
                    {
                        "algo": stage.algo,
                        "run_dir": str(run_root / name),
                        "config_toml": to_toml(spec.run_config(variant, seed, name, init_from=start)),
                        "teacher": str(run_root / stage.teacher) if stage.teacher else None,
                        "note": str(run_root / "tasks" / f"train_{name}.json"),
                    },
                    tuple(trained[n] for n in stage.needs),
                )
                nodes.append(node)
                trained[name] = node.id
            seed_merges = []
            for setting in spec.settings:
                where = f"{prefix}/{setting.name}" if setting.name else prefix
                cfg_toml = to_toml(spec.eval_config(variant, seed, setting))
                seed_merges.append(_evaluation(spec, nodes, where, run_root / setting.folder, cfg_toml, trained).id)
            merges += seed_merges
            if spec.report is not None:  # parse_sweep allows it only with the one default setting
                animations, frames = spec.report
                payload = {"run_root": str(run_root), "animations": animations, "max_frames": frames}
                nodes.append(Node(f"{prefix}/report", "report", payload, tuple(seed_merges)))
    summaries = str(spec.summaries) if spec.summaries else None
    payload = {"root": str(root), "summaries": summaries, "command": f"crowdplan sweep {spec.source}"}
    nodes.append(Node("aggregate", "aggregate", payload, tuple(merges)))
    return nodes


def _evaluation(spec: SweepSpec, nodes: list[Node], where: str, ev: Path, cfg_toml: str, trained: dict) -> Node:
    """The shard tasks of every policy in one setting (results in ``ev``), and the merge after them (returned)."""
    run_root = ev.parent
    shard_ids = []
    for label in spec.policies:
        what = spec.evaluated(label)
        # a sampling policy draws from one generator across cases: one shard (evaluation/shards.py)
        ranges = shard_ranges(0, spec.episodes, 1 if what.mode == "sample" else spec.shards)
        for start, count in ranges:
            node = Node(
                f"{where}/eval_{label}_{start}-{start + count - 1}",
                "eval_shard",
                {
                    "label": label,
                    "policy": what.policy,
                    "mode": what.mode,
                    "model": str(run_root / what.stage) if what.stage else None,
                    "nearest": label in spec.nearest,
                    "config_toml": cfg_toml,
                    "phase": spec.phase,
                    "start": start,
                    "count": count,
                    "out": str(ev / "shards" / f"{label}_{start}.json"),
                    "records": spec.report is not None and start < RECORDS_KEPT,
                    "records_kept": RECORDS_KEPT,
                },
                (trained[what.stage],) if what.stage else (),
            )
            nodes.append(node)
            shard_ids.append(node.id)
    payload = {
        "eval_dir": str(ev),
        "labels": list(spec.policies),
        "phase": spec.phase,
        "episodes": spec.episodes,
        "config_toml": cfg_toml,
    }
    merge = Node(f"{where}/merge", "merge", payload, tuple(shard_ids))
    nodes.append(merge)
    return merge


def write_run_configs(spec: SweepSpec, root: Path) -> None:
    """Each seed's resolved config beside its runs, for people and for ``crowdplan evaluate --config``."""
    for variant in spec.variants():
        for seed in spec.seeds:
            folder = root / spec.variant_dir(variant) / f"seed{seed}"
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "config.toml").write_text(to_toml(spec.run_config(variant, seed)))
