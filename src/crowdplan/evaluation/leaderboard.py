"""docs/benchmark.md: the suite's leaderboard, written from the per-policy JSON files of ``crowdplan benchmark``.

Never typed by hand: ``crowdplan benchmark --table docs/data/suite --md docs/benchmark.md``
rewrites it, and a test fails when it is out of date with the JSON files.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from crowdplan.errors import CrowdplanError

# Policies in this order first (the baselines, then the shipped models); any others after, by name.
ORDER = (
    "straight",
    "orca",
    "dvl",
    "sarl",
    "a2cmp",
    "a2cmp_attention",
    "a2cmp_attention_dense",
    "dvl_unicycle",
    "a2cmp_attention_unicycle",
    "sarl_robust",
    "sarl_robust_shield",
    "a2cmp_robust",
    "a2cmp_robust_shield",
    "a2cmp_robust_unicycle",
    "a2cmp_robust_unicycle_shield",
)
SEED = re.compile(r"^(?P<policy>.+)-s(?P<seed>\d+)$")  # labels <policy>-s<k>: seed k of one training recipe
README_BEGIN, README_END = "<!-- benchmark:means -->", "<!-- /benchmark:means -->"
INTRO = """\
Suite `{suite}`, {episodes} test cases per cell (test case *i* of a cell is the same crowd for every
policy), written by `crowdplan benchmark --policy P --episodes {episodes}{sets} --out {source}`.
Mean success is the unweighted mean over the cells. Definitions of the cells and metrics, and what
the suite shows: [world.md](world.md#the-benchmark-suite). In brief: *min sep.* is the smallest
robot-to-human surface gap of an episode, averaged over episodes; *intrusion share* the share of
steps with a human closer than `sim.discomfort_dist_m` (0.2 m); *irregularity* the mean angle between
the robot's velocity and the straight line to its goal; *of which obstacles* the episodes ended on a
wall, pillar or table. DVL, SARL, A2CMP and A2CMP-attention are the shipped weights, trained in the
paper's open world of 5 ORCA humans, and drive as if there were no walls; so do
`a2cmp_attention_dense` (A2CMP-attention trained among 10, then 20 humans), `dvl_unicycle` and
`a2cmp_attention_unicycle` (trained for a robot that turns at most π/4 a step, judged in the suite's
unicycle variant, [benchmark-unicycle.md](benchmark-unicycle.md)). `a2cmp_robust` is
A2CMP-attention fine-tuned across the suite's worlds on training cases
([world.md](world.md#learned-policies-among-obstacles)), `a2cmp_robust_unicycle` the unicycle
A2CMP-attention fine-tuned the same way, `sarl_robust` the shipped SARL fine-tuned the same way by
deep V-learning, and `<policy>_shield` the same models behind the safety shield
(`--shield`, [world.md](world.md#the-safety-shield)); results
labelled `<policy>-s<k>` are training seeds of one recipe, shown as one row, mean ± sample standard
deviation over the seeds.
*Run time* is one run on the shared 2-core machine (the sum over seeds for a seeds row).\
"""


class LeaderboardError(CrowdplanError):
    """The suite's JSON files are missing or disagree."""


def load_results(folder: str | Path) -> list[dict]:
    """Every ``*.json`` of ``folder``, baselines first; one-line errors for a missing folder or mixed suites."""
    path = Path(folder)
    files = sorted(path.glob("*.json")) if path.is_dir() else []
    if not files:
        raise LeaderboardError(
            f"no benchmark results (*.json) in {str(path)!r}; run `crowdplan benchmark --out {path}`"
        )
    results = []
    for f in files:
        try:
            data = json.loads(f.read_text())
            data["suite"], data["cells"], data["policy"]  # noqa: B018 (the keys every result has)
        except (ValueError, KeyError, TypeError) as exc:
            raise LeaderboardError(f"{f} is not a `crowdplan benchmark` result ({exc}); rerun the benchmark") from None
        results.append(data)
    suites = {(r["suite"], r["episodes_per_cell"], tuple(r["cells"])) for r in results}
    if len(suites) > 1:
        raise LeaderboardError(
            f"the results in {str(path)!r} come from different suites, case counts or cell sets; "
            "rerun every policy with the same `crowdplan benchmark` options"
        )
    variants = {tuple(r.get("variant") or ()) for r in results}
    if len(variants) > 1:
        named = "; ".join(", ".join(v) or "the suite as defined" for v in sorted(variants))
        raise LeaderboardError(
            f"the results in {str(path)!r} ran under different settings ({named}); "
            "keep each variant of the suite in a folder of its own"
        )
    rank = {p: i for i, p in enumerate(ORDER)}
    return sorted(_merge_seeds(results), key=lambda r: (rank.get(r["policy"], len(ORDER)), r["policy"]))


def _merge_seeds(results: list[dict]) -> list[dict]:
    """Results labelled ``<policy>-s<k>`` become one result of ``policy`` with ``seeds`` and standard deviations."""
    groups: dict[str, list[dict]] = {}
    out = []
    for r in results:
        m = SEED.match(r["policy"])
        if m:
            groups.setdefault(m["policy"], []).append(r)
        else:
            out.append(r)
    for policy, runs in groups.items():
        if any(r["policy"] == policy for r in out):
            raise LeaderboardError(f"{policy!r} has both a single result and seed results; keep one kind")
        means = {k: _seeds_mean([r["means"][k] for r in runs]) for k in runs[0]["means"]}
        cells = {}
        for cell, axes in runs[0]["cells"].items():
            rates = [r["cells"][cell]["success_rate"] for r in runs]
            cells[cell] = {**axes, "success_rate": _seeds_mean(rates), "success_std": _std(rates)}
        out.append(
            {
                **runs[0],
                "policy": policy,
                "seeds": len(runs),
                "means": means,
                "success_std": _std([r["means"]["success_rate"] for r in runs]),
                "cells": cells,
                "seconds": sum(r.get("seconds") or 0.0 for r in runs),
            }
        )
    return out


def _seeds_mean(values: list) -> float:
    finite = [v for v in values if isinstance(v, (int, float)) and math.isfinite(v)]
    return sum(finite) / len(finite) if finite else math.nan


def _std(values: list[float]) -> float:
    n = len(values)
    if n < 2:
        return math.nan
    mean = sum(values) / n
    return math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))


def _success(r: dict, cell: dict | None = None) -> str:
    """A mean success, with the spread over seeds where there are seeds."""
    if cell is not None:
        if "success_std" in cell:
            return f"{_f(cell['success_rate'])} ± {_f(cell['success_std'])}<br>({r['seeds']} seeds)"
        lo, hi = cell["success_ci95"]
        return f"{_f(cell['success_rate'])}<br>[{_f(lo)}, {_f(hi)}]"
    mean = _f(r["means"]["success_rate"], 3)
    return f"{mean} ± {_f(r['success_std'], 3)}" if "seeds" in r else mean


def readme_means(results: list[dict]) -> str:
    """The README's block: each policy's means over the suite's cells."""
    lines = [
        README_BEGIN,
        "| policy | seeds | success | collision | of which obstacles | timeout | min sep. m |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        m = r["means"]
        lines.append(
            f"| {r['policy']} | {r.get('seeds', '–')} | **{_success(r)}** | {_f(m['collision_rate'], 3)} "
            f"| {_f(m['obstacle_collision_rate'], 3)} | {_f(m['timeout_rate'], 3)} | {_f(m['min_separation_m'])} |"
        )
    lines.append(README_END)
    return "\n".join(lines)


def fill_readme(text: str, results: list[dict]) -> str:
    """``text`` with its ``<!-- benchmark:means -->`` block (if it has one) rewritten from ``results``."""
    if README_BEGIN not in text:
        return text
    start = text.index(README_BEGIN)
    stop = text.index(README_END, start) + len(README_END) if README_END in text[start:] else start + len(README_BEGIN)
    return text[:start] + readme_means(results) + text[stop:]


def _f(value, digits: int = 2) -> str:
    return f"{value:.{digits}f}" if isinstance(value, (int, float)) and math.isfinite(value) else "–"


def leaderboard_markdown(results: list[dict], source: str = "docs/data/suite", page: str = "docs/benchmark.md") -> str:
    """The page ``page`` of the results in ``source``: the suite means per policy, success per cell, the cells' axes."""
    first = results[0]
    policies = [r["policy"] for r in results]
    variant = first.get("variant") or []
    sets = "".join(f" --set {v}" for v in variant)  # a variant names its settings in the command
    intro = INTRO.format(suite=first["suite"], episodes=first["episodes_per_cell"], sets=sets, source=source)
    if variant:
        intro += f"\n\n**A variant of the suite:** every cell runs with {', '.join(f'`{v}`' for v in variant)}."
    lines = [
        "# Benchmark leaderboard" + (f" ({', '.join(variant)})" if variant else ""),
        "",
        f"<!-- Generated by `crowdplan benchmark --table {source} --md {page}`; "
        "edit the JSON files or evaluation/leaderboard.py, not this page. -->",
        "",
        intro,
        "",
        f"## Means over the {len(first['cells'])} cells",
        "",
        "| policy | success | collision | of which obstacles | timeout | min sep. m | intrusion share "
        "| irregularity rad | run time s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        m = r["means"]
        lines.append(
            f"| {r['policy']} | **{_success(r)}** | {_f(m['collision_rate'], 3)} "
            f"| {_f(m['obstacle_collision_rate'], 3)} | {_f(m['timeout_rate'], 3)} | {_f(m['min_separation_m'])} "
            f"| {_f(m['intrusion_share'])} | {_f(m['path_irregularity_rad'])} | {_f(r.get('seconds'), 0)} |"
        )
    lines += [
        "",
        "## Success per cell (below each rate: its 95% Wilson interval, or the spread over seeds)",
        "",
        "| cell | scene | humans | models | robot seen | " + " | ".join(policies) + " |",
        "|---|---|---|---|---|" + "---|" * len(policies),
    ]
    for cell, axes in first["cells"].items():
        rates = [_success(r, r["cells"][cell]) for r in results]
        seen = "yes" if axes["robot_visible"] else "no"
        lines.append(
            f"| {cell} | {axes['scene']} | {axes['humans']} | {axes['models']} | {seen} | " + " | ".join(rates) + " |"
        )
    lines += ["", f"Per-cell collision, timeout, time and social metrics: `{source}/<policy>.md`.", ""]
    return "\n".join(lines)
