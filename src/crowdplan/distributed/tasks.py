"""The bodies of a sweep's tasks: plain functions of a small payload and their dependencies' results.

Each writes only into its own run folder and returns a small dict (paths, counts,
summaries), which is all that travels through Ray's object store. Every body is
idempotent: a retried or resumed task finds what an earlier attempt left and
continues from it (a training run resumes from its last checkpoint), so the
results do not depend on where or how often a task ran.
"""

from __future__ import annotations

import csv
import json
import os
import time
import tomllib
from pathlib import Path

from crowdplan.config import config_from_dict
from crowdplan.distributed.ray_env import limit_threads, provenance


def _config(payload: dict):
    return config_from_dict(tomllib.loads(payload["config_toml"]))


def _note_attempt(payload: dict) -> int:
    """Record this attempt's host and process in ``tasks/<name>.json`` beside the run; returns the attempt number.

    Kept outside the run folder, which the trainer creates itself. The process id lets an
    operator (or the fault test) find the worker; the count shows retries happened.
    """
    note = Path(payload["note"])
    note.parent.mkdir(parents=True, exist_ok=True)
    previous = json.loads(note.read_text()).get("attempts", 0) if note.is_file() else 0
    info = {"attempts": previous + 1, "pid": os.getpid(), "started": time.strftime("%Y-%m-%dT%H:%M:%S"), **provenance()}
    tmp = note.with_suffix(".tmp")
    tmp.write_text(json.dumps(info, indent=2) + "\n")
    tmp.replace(note)
    return previous + 1


def train_task(payload: dict, *deps: dict) -> dict:
    """Train one DVL or A2CMP run, resuming a partial run from its last checkpoint."""
    from crowdplan.pipeline import run_status
    from crowdplan.training.checkpoint import load_checkpoint
    from crowdplan.training.train import train

    attempt = _note_attempt(payload)
    run_dir = Path(payload["run_dir"])
    last = run_dir / "checkpoints" / "last.safetensors"
    status = run_status(run_dir)
    resumed_from = load_checkpoint(last)[1].get("episode") if status == "partial" and last.is_file() else None
    if status != "done":
        train(
            payload["algo"],
            _config(payload),
            run_dir,
            resume=status == "partial",
            # a folder without run.json holds nothing resumable (killed while being created)
            overwrite=status == "missing" and run_dir.exists(),
            teacher=payload.get("teacher"),  # a DVL stage's run (a dependency), or None
            progress=False,
        )
    meta = load_checkpoint(last)[1]
    return {
        "run_dir": str(run_dir),
        "attempt": attempt,
        "resumed_from_episode": resumed_from,
        "was_done": status == "done",
        "train_elapsed_s": meta.get("elapsed_s"),
    }


def eval_shard_task(payload: dict, *deps: dict) -> dict:
    """Evaluate one policy on one case range; the rows go to a file, only its path comes back.

    With ``records`` the episodes of the cases below ``records_kept`` go to an .npz beside the
    rows, for the seed's report.
    """
    from crowdplan.evaluation.shards import PolicySpec, run_shard
    from crowdplan.records import save_records

    cfg = _config(payload)
    spec = PolicySpec(
        payload["policy"], payload.get("model"), payload.get("mode", "greedy"), payload.get("nearest", False)
    )
    keep = bool(payload.get("records"))
    shard = run_shard(cfg, spec, payload["phase"], payload["start"], payload["count"], keep_records=keep)
    path = Path(payload["out"])
    path.parent.mkdir(parents=True, exist_ok=True)
    out = {"path": str(path), "label": payload["label"], "start": shard.start, "count": len(shard.rows)}
    if keep and shard.records:
        kept = shard.records[: payload["records_kept"] - shard.start]
        out["records"] = str(save_records(kept, path.with_suffix(".npz"), cfg))
    doc = {"start": shard.start, "rows": shard.rows, "decision_time_s": shard.decision_time_s}
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps({**doc, "decisions": shard.decisions}) + "\n")
    tmp.replace(path)
    return out


def merge_task(payload: dict, *shards: dict) -> dict:
    """Merge a run's shards into ``eval/summary.json`` (policy -> summary) and one episode CSV per policy.

    Shards that saved episodes are joined, in case order, into ``eval/records_<policy>.npz``.
    """
    from crowdplan.evaluation.shards import ShardResult, merge_shards
    from crowdplan.records import load_records, save_records

    by_policy: dict[str, list[ShardResult]] = {}
    saved: dict[str, list[tuple[int, str]]] = {}
    for s in shards:
        res = s["result"]
        doc = json.loads(Path(res["path"]).read_text())
        shard = ShardResult(doc["start"], doc["rows"], doc["decision_time_s"], doc["decisions"])
        by_policy.setdefault(res["label"], []).append(shard)
        if res.get("records"):
            saved.setdefault(res["label"], []).append((res["start"], res["records"]))
    ev = Path(payload["eval_dir"])
    summaries = {}
    for policy in payload["labels"]:
        summary, rows, _ = merge_shards(by_policy[policy], payload["phase"])
        summaries[policy] = summary
        with open(ev / f"episodes_{policy}.csv", "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        if policy in saved:
            records = [rec for _, f in sorted(saved[policy]) for rec in load_records(f)[0]]
            save_records(records, ev / f"records_{policy}.npz", _config(payload))
    (ev / "summary.json").write_text(json.dumps(summaries, indent=2) + "\n")
    return {"summary": str(ev / "summary.json"), "episodes": payload["episodes"]}


def report_task(payload: dict, *merged: dict) -> dict:
    """One seed's pages, figures and HTML report, as a one-seed ``crowdplan reproduce`` writes them.

    ``eval/table3.md`` and ``eval/summary_100.json`` come from the merged summary and the
    saved episodes of the first 100 cases; ``figures/`` when the seed has the paper's three runs.
    """
    from crowdplan.config.legacy import load_stored_config
    from crowdplan.records import load_records
    from crowdplan.visualization.report import write_report
    from crowdplan.visualization.seed_files import first_cases, write_figures, write_table3_pages

    root = Path(payload["run_root"])
    ev, cfg = root / "eval", load_stored_config(root / "config.toml")
    full = json.loads((ev / "summary.json").read_text())
    saved = {p: ev / f"records_{p}.npz" for p in full}
    if all(f.is_file() for f in saved.values()):
        first100 = {p: first_cases(load_records(f)[0], full[p], cfg) for p, f in saved.items()}
        write_table3_pages(ev, full, first100, next(iter(full.values()))["episodes"])
    paper_runs = all((root / r).is_dir() for r in ("dvl", "a2cmp_noil", "a2cmp"))
    if paper_runs and "a2cmp" in saved and saved["a2cmp"].is_file():
        write_figures(root)
    html, _ = write_report(
        root, root / "report.html", animations=payload["animations"], max_frames=payload["max_frames"], progress=False
    )
    return {"report": str(html)}


def aggregate_task(payload: dict, *merged: dict) -> dict:
    """The results tables of the whole sweep, from the run folders."""
    from crowdplan.evaluation.aggregate import write_results

    js, md = write_results([payload["root"]], payload["root"])
    out: dict[str, str | list[str]] = {"results_json": str(js), "results_md": str(md)}
    if payload.get("summaries"):
        from crowdplan.evaluation.aggregate import write_table_summaries

        files = write_table_summaries([payload["root"]], payload["summaries"], payload["command"])
        out["summaries"] = [str(f) for f in files]
    return out


TASKS = {
    "train": train_task,
    "eval_shard": eval_shard_task,
    "merge": merge_task,
    "report": report_task,
    "aggregate": aggregate_task,
}


def execute(kind: str, payload: dict, *deps: dict) -> dict:
    """Run one task body with one thread, timing it; the wrapper every executor calls."""
    limit_threads()
    t0 = time.perf_counter()
    result = TASKS[kind](payload, *deps)
    return {"result": result, "seconds": time.perf_counter() - t0, "pid": os.getpid(), "provenance": provenance()}
