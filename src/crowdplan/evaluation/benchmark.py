"""The benchmark suite ``crowdplan-suite-v1``: a fixed matrix of cells over the worlds of docs/world.md.

Each cell is a set of config overrides on top of the user's config (whose ``[world]``
the cell replaces); every cell runs the same indexed test cases ``0 .. episodes-1``,
so a cell's case 7 is the same crowd for every policy. The cells and their settings
are the suite's version: change them and :data:`SUITE` changes. Why these cells,
and what each metric means: docs/benchmark.md.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path

from crowdplan.config import Config, apply_overrides, config_from_dict, config_to_dict
from crowdplan.errors import CrowdplanError

SUITE = "crowdplan-suite-v1"
EPISODES = 100  # test cases per cell of the published leaderboard (docs/data/suite)
_MIX = (
    'world.human_models=["orca","social_force","constant_velocity","standing"]',
    "world.model_shares=[0.25,0.25,0.25,0.25]",
)


def _only(model: str) -> tuple[str, ...]:
    return (f'world.human_models=["{model}"]', "world.model_shares=[1]")


_INVISIBLE = ("sim.robot_visible=false",)
# Open crossings of 10 and 20 humans use the radii of the project's crowd-size tables (docs/results.md).
_TEN, _TWENTY = ("sim.n_humans=10", "sim.circle_radius_m=5"), ("sim.n_humans=20", "sim.circle_radius_m=6")
CELLS: dict[str, tuple[str, ...]] = {
    "circle-orca-5-visible": ("sim.n_humans=5",),
    "circle-orca-5-invisible": ("sim.n_humans=5", *_INVISIBLE),
    "circle-orca-10-invisible": (*_TEN, *_INVISIBLE),
    "circle-orca-20-invisible": (*_TWENTY, *_INVISIBLE),
    "square-orca-10-invisible": ("sim.n_humans=10", *_INVISIBLE, "sim.scenario=square_crossing"),
    "circle-sf-5": ("sim.n_humans=5", *_only("social_force")),
    "circle-sf-10": (*_TEN, *_only("social_force")),
    "circle-cv-10": (*_TEN, *_only("constant_velocity")),
    "circle-standing-5": ("sim.n_humans=5", *_only("standing")),
    "circle-mix-10": (*_TEN, *_MIX),
    "circle-mix-groups-10": (
        *_TEN,
        *_MIX,
        "world.group_size=2",
        "world.human_v_pref_range=[0.6,1.3]",
        "world.human_radius_range=[0.25,0.4]",
    ),
    "circle-replay-10": (*_TEN, *_only("replay")),
    "corridor-orca-5": ("sim.n_humans=5", "world.scene=corridor"),
    "corridor-sf-5": ("sim.n_humans=5", "world.scene=corridor", *_only("social_force")),
    "room-sf-5": ("sim.n_humans=5", "world.scene=room", *_only("social_force")),
    "room-mix-8": ("sim.n_humans=8", "world.scene=room", *_MIX),
    "obstacles-orca-5": ("sim.n_humans=5", "world.scene=random_obstacles"),
    "obstacles-mix-10": ("sim.n_humans=10", "world.scene=random_obstacles", *_MIX),
}
# Per-cell keys averaged over the cells into the policy's suite means.
MEAN_KEYS = (
    "success_rate",
    "collision_rate",
    "timeout_rate",
    "obstacle_collision_rate",
    "min_separation_m",
    "intrusion_share",
    "path_irregularity_rad",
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


def cell_config(base: Config, cell: str, extra: tuple[str, ...] = ()) -> Config:
    """The user's config with a cell's overrides, then ``extra`` (the user's ``[world]`` is replaced by the cell's)."""
    data = config_to_dict(dataclasses.replace(base, world=type(base.world)()))
    return config_from_dict(apply_overrides(data, (*CELLS[cell], *extra)))


WORLD_SECTIONS = ("sim", "orca", "reward", "actions", "world")  # what the suite fixes: the world and the robot


def variant_settings(base: Config, cells: list[str]) -> list[str]:
    """Where a run's cells differ from the suite's own, as sorted ``section.key=value`` (empty: the suite).

    ``--set`` and ``--config`` reach every cell; a run under a unicycle robot, say, is
    a variant of the suite, and the leaderboard keeps variants apart. Only the world
    and the robot count (:data:`WORLD_SECTIONS`): training sections never reach a cell.
    """
    out: set[str] = set()
    default = type(base)()
    for cell in cells:
        ours, suite = config_to_dict(cell_config(base, cell)), config_to_dict(cell_config(default, cell))
        for section in WORLD_SECTIONS:
            out.update(
                f"{section}.{key}={json.dumps(value)}"
                for key, value in ours[section].items()
                if value != suite[section][key]
            )
    return sorted(out)


def describe(cfg: Config) -> dict:
    """A cell's axes: scene, crowd size, human models and whether the humans see the robot."""
    scene = cfg.world.scene if cfg.world.scene != "open" else cfg.sim.scenario.replace("_crossing", "")
    models = "+".join(cfg.world.human_models) or cfg.sim.human_policy
    if cfg.world.group_size > 1:
        models += f" (groups of {cfg.world.group_size})"
    return {"scene": scene, "humans": cfg.sim.n_humans, "models": models, "robot_visible": cfg.sim.robot_visible}


def _mean(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return sum(finite) / len(finite) if finite else math.nan


def run_cell(base: Config, make_policy, cell: str, episodes: int, batch_size: int = 10) -> dict:
    """One cell's row: its axes and overrides, outcome and social metrics, and its seconds."""
    from crowdplan.evaluation.runner import evaluate
    from crowdplan.evaluation.social import cell_summary

    cfg = cell_config(base, cell)
    t0 = time.perf_counter()
    result = evaluate(cfg, make_policy(cfg), episodes, "test", batch_size=batch_size)
    row = cell_summary(result.records, cfg.sim.discomfort_dist_m)
    return {**describe(cfg), "overrides": list(CELLS[cell]), **row, "seconds": time.perf_counter() - t0}


def collect(base: Config, rows: dict[str, dict], episodes: int) -> dict:
    """The results of cells' rows (in the suite's order) as plain data: the rows, their means and total seconds."""
    means = {k: _mean([r[k] for r in rows.values()]) for k in MEAN_KEYS}
    return {
        "suite": SUITE,
        "episodes_per_cell": episodes,
        "variant": variant_settings(base, list(rows)),
        "mean_success": means["success_rate"],
        "means": means,
        "seconds": sum(r["seconds"] for r in rows.values()),
        "cells": rows,
    }


def run_benchmark(base: Config, make_policy, cells: list[str], episodes: int, batch_size: int = 10) -> dict:
    """Evaluate ``make_policy(cfg)`` on each cell, one after another; the results as plain data."""
    return collect(base, {c: run_cell(base, make_policy, c, episodes, batch_size) for c in cells}, episodes)


def _ci(ci: list) -> str:
    return f"[{ci[0]:.2f}, {ci[1]:.2f}]" if all(isinstance(v, float) and math.isfinite(v) for v in ci) else "–"


def _num(value, digits: int = 2) -> str:
    return f"{value:.{digits}f}" if isinstance(value, (int, float)) and math.isfinite(value) else "–"


def _time(row: dict) -> str:
    t = row["nav_time_s"]
    return f"{t:.2f} {_ci(row['nav_time_ci95'])}" if isinstance(t, float) and math.isfinite(t) else "–"


def to_markdown(policy: str, result: dict) -> str:
    """One table row per cell, then the means over the cells."""
    variant = result.get("variant") or []
    lines = [
        f"# {policy} on {result['suite']} ({result['episodes_per_cell']} test cases per cell)",
        "",
        *([f"A variant of the suite: every cell with {', '.join(f'`{v}`' for v in variant)}.", ""] if variant else []),
        "| cell | success (95% CI) | collision (obstacle) | timeout | time s (95% CI) | min sep. m "
        "| intrusion share | intrusions/ep. | irregularity rad |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for cell, r in result["cells"].items():
        lines.append(
            f"| {cell} | {r['success_rate']:.2f} {_ci(r['success_ci95'])} | {r['collision_rate']:.2f} "
            f"({r['obstacle_collision_rate']:.2f}) | {r['timeout_rate']:.2f} | {_time(r)} "
            f"| {_num(r['min_separation_m'])} | {_num(r['intrusion_share'])} "
            f"| {_num(r['intrusions_per_episode'])} | {_num(r['path_irregularity_rad'])} |"
        )
    lines += ["", f"mean success over {len(result['cells'])} cells: {result['mean_success']:.3f}", ""]
    return "\n".join(lines)


def write_results(policy: str, result: dict, out_dir: str | Path) -> tuple[Path, Path]:
    """``<policy>.json`` and ``<policy>.md`` in ``out_dir`` (created if missing); strict JSON (NaN: null)."""
    from crowdplan.evaluation.runner import strict_json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out / f"{policy}.json", out / f"{policy}.md"
    json_path.write_text(json.dumps(strict_json({"policy": policy, **result}), indent=2) + "\n")
    md_path.write_text(to_markdown(policy, result))
    return json_path, md_path
