"""The pages and figures of one seed's reproduce folder, written by ``reproduce`` and by a sweep's report task.

So a ``reproduce --seeds`` seed folder holds what a one-seed ``reproduce`` writes
(``eval/table3.md``, ``eval/summary_100.json``, ``figures/``) and not a copy made
another way.
"""

from __future__ import annotations

import json
from pathlib import Path

from crowdplan.config import Config

PAPER_CASES = 100  # the paper's test count: Table 3 is also shown on the first 100 cases


def first_cases(records, summary: dict, cfg: Config) -> dict:
    """The summary of the first 100 test cases, with the whole run's decision time."""
    from crowdplan.evaluation.metrics import summarize

    head = summarize(records[:PAPER_CASES], cfg.reward, cfg.sim.discomfort_dist_m)
    return {**head, "decision_time_ms": summary["decision_time_ms"]}


def write_table3_pages(ev: Path, full: dict, first100: dict, episodes: int) -> None:
    """``summary_100.json`` and ``table3.md`` (all cases, then the first 100) in the evaluation folder."""
    from crowdplan.evaluation.table import table3

    (ev / "summary_100.json").write_text(json.dumps(first100, indent=2) + "\n")
    text = (
        f"## Test protocol, {episodes} cases\n\n{table3(full, markdown=True)}\n\n"
        f"## First 100 test cases (the paper's count)\n\n{table3(first100, markdown=True)}\n"
    )
    (ev / "table3.md").write_text(text)


def write_figures(out: Path) -> None:
    """Figure 4's training curves (DVL, the ablation, A2CMP) with their convergence, and Figure 5's trajectories."""
    from crowdplan.records import load_records
    from crowdplan.visualization.curves import plot_training_curves
    from crowdplan.visualization.trajectories import trajectory_grid

    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    runs = [out / r for r in ("dvl", "a2cmp_noil", "a2cmp")]
    summary = plot_training_curves(runs, figs / "figure4_training_curves.png")
    (figs / "convergence.json").write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
    recs, _ = load_records(out / "eval" / "records_a2cmp.npz")
    trajectory_grid(recs[:4], figs / "figure5_a2cmp_trajectories.png")


def _jsonable(obj):
    import dataclasses

    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return _jsonable(dataclasses.asdict(obj))
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return obj
