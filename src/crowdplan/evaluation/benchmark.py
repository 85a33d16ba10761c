"""A fixed matrix of evaluation cells over the worlds of docs/world.md (issue 17 item 3, a skeleton).

Each cell is a set of config overrides on top of the user's config; every cell
runs the same indexed test cases ``0 .. episodes-1``, so a cell's case 7 is the
same crowd for every policy. The cells and their settings are the suite's
version: change them and the version changes.

Not done (issue 17 item 3): path irregularity and personal-space metrics beyond
discomfort, confidence intervals on times, a leaderboard over several policies,
and batching across cells.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from crowdplan.config import Config, apply_overrides, config_from_dict, config_to_dict
from crowdplan.errors import CrowdplanError

SUITE = "crowdplan-suite-0-skeleton"
_MIX = [
    'world.human_models=["orca","social_force","constant_velocity","standing"]',
    "world.model_shares=[0.25,0.25,0.25,0.25]",
]
_SF = ['world.human_models=["social_force"]', "world.model_shares=[1]"]
CELLS: dict[str, tuple[str, ...]] = {
    "circle-orca-5-visible": ("sim.n_humans=5",),
    "circle-orca-5-invisible": ("sim.n_humans=5", "sim.robot_visible=false"),
    "circle-orca-10-invisible": ("sim.n_humans=10", "sim.robot_visible=false"),
    "circle-orca-20-invisible": ("sim.n_humans=20", "sim.robot_visible=false"),
    "square-orca-10-invisible": ("sim.n_humans=10", "sim.robot_visible=false", "sim.scenario=square_crossing"),
    "circle-sf-5": ("sim.n_humans=5", *_SF),
    "circle-sf-10": ("sim.n_humans=10", *_SF),
    "circle-standing-5": ("sim.n_humans=5", 'world.human_models=["standing"]', "world.model_shares=[1]"),
    "circle-mix-10": ("sim.n_humans=10", *_MIX),
    "circle-mix-groups-10": (
        "sim.n_humans=10",
        *_MIX,
        "world.group_size=2",
        "world.human_v_pref_range=[0.6,1.3]",
        "world.human_radius_range=[0.25,0.4]",
    ),
    "circle-replay-10": ("sim.n_humans=10", 'world.human_models=["replay"]', "world.model_shares=[1]"),
    "corridor-orca-5": ("sim.n_humans=5", "world.scene=corridor"),
    "corridor-sf-5": ("sim.n_humans=5", "world.scene=corridor", *_SF),
    "room-sf-5": ("sim.n_humans=5", "world.scene=room", *_SF),
    "room-mix-8": ("sim.n_humans=8", "world.scene=room", *_MIX),
    "obstacles-orca-5": ("sim.n_humans=5", "world.scene=random_obstacles"),
    "obstacles-mix-10": ("sim.n_humans=10", "world.scene=random_obstacles", *_MIX),
}
KEYS = (
    "success_rate",
    "collision_rate",
    "timeout_rate",
    "nav_time_s",
    "discomfort_frequency",
    "mean_min_separation_m",
    "success_ci95",
)


class BenchmarkError(CrowdplanError):
    """A benchmark request names unknown cells."""


def select_cells(names: str | None) -> list[str]:
    """The cells of a comma-separated list (all when None), in the suite's order."""
    if not names:
        return list(CELLS)
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    unknown = [n for n in wanted if n not in CELLS]
    if unknown:
        raise BenchmarkError(f"unknown benchmark cell {unknown[0]!r}; the cells are: {', '.join(CELLS)}")
    return [n for n in CELLS if n in wanted]


def cell_config(base: Config, cell: str) -> Config:
    """The user's config with a cell's overrides (the user's ``[world]`` is replaced by the cell's)."""
    data = config_to_dict(dataclasses.replace(base, world=type(base.world)()))
    return config_from_dict(apply_overrides(data, CELLS[cell]))


def run_benchmark(base: Config, make_policy, cells: list[str], episodes: int, batch_size: int = 10) -> dict:
    """Evaluate ``make_policy(cfg)`` on each cell; the results as plain data."""
    from crowdplan.evaluation.runner import evaluate

    rows = {}
    for cell in cells:
        cfg = cell_config(base, cell)
        summary = evaluate(cfg, make_policy(cfg), episodes, "test", batch_size=batch_size).summary
        rows[cell] = {k: summary[k] for k in KEYS}
    mean = sum(r["success_rate"] for r in rows.values()) / max(len(rows), 1)
    return {"suite": SUITE, "episodes_per_cell": episodes, "cells": rows, "mean_success": mean}


def to_markdown(policy: str, result: dict) -> str:
    """One table row per cell, then the mean success over the cells."""
    lines = [
        f"# {policy} on {result['suite']} ({result['episodes_per_cell']} test cases per cell)",
        "",
        "| cell | success | collision | timeout | time (s) | discomfort | min sep. (m) |",
        "|---|---|---|---|---|---|---|",
    ]
    for cell, r in result["cells"].items():
        lines.append(
            f"| {cell} | {r['success_rate']:.3f} | {r['collision_rate']:.3f} | {r['timeout_rate']:.3f} | "
            f"{r['nav_time_s']:.2f} | {r['discomfort_frequency']:.3f} | {r['mean_min_separation_m']:.3f} |"
        )
    lines += ["", f"mean success over {len(result['cells'])} cells: {result['mean_success']:.3f}", ""]
    return "\n".join(lines)


def write_results(policy: str, result: dict, out_dir: str | Path) -> tuple[Path, Path]:
    """``<policy>.json`` and ``<policy>.md`` in ``out_dir`` (created if missing)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out / f"{policy}.json", out / f"{policy}.md"
    json_path.write_text(json.dumps({"policy": policy, **result}, indent=2, allow_nan=True) + "\n")
    md_path.write_text(to_markdown(policy, result))
    return json_path, md_path
