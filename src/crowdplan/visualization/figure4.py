"""The paper's Figure 4 in its own form: one panel per method, average reward per episode over seeds.

Figure 4 shows (a) deep V-learning, (b) A2CMP without imitation and (c) A2CMP, each
one reward curve. Here each panel overlays one curve per training distribution
(``sim.train_positions``), the mean over seeds of each seed's moving-average reward,
with the seeds' range shaded. The mean is taken over the episodes every seed has
reached, so a run still in progress shortens its group's curve rather than biasing it.
Convergence is :func:`~crowdplan.visualization.curves.convergence_episode` of the
mean curve: the first episode after which it stays within 10% of its range of its
final value, holding for at least one averaging window.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crowdplan.errors import CrowdplanError
from crowdplan.visualization.common import new_figure, save_figure
from crowdplan.visualization.curves import convergence_episode, load_run, moving_average

# Panel order and titles of the paper's Figure 4; keys are run.json's "algo".
PANELS = {"dvl": "(a) deep V-learning", "a2cmp_noil": "(b) A2CMP without IL", "a2cmp": "(c) A2CMP"}
PAPER_CONVERGENCE = {"dvl": 8000, "a2cmp_noil": 6000, "a2cmp": 4000}  # §IV.C, "about"


@dataclass(frozen=True)
class GroupCurve:
    """One curve of the figure: a method under a training distribution, averaged over seeds."""

    algo: str
    distribution: str
    seeds: int
    episodes: int  # episodes every seed has reached (the curve's length)
    final_reward_ma: float  # last point of the mean curve
    convergence_episode: int | None
    paper_convergence: int


def run_algo(run_dir: Path) -> str:
    """The method of a run folder, from its run.json (``dvl``, ``a2cmp`` or ``a2cmp_noil``)."""
    info = run_dir / "run.json"
    try:
        algo = json.loads(info.read_text()).get("algo")
    except (OSError, json.JSONDecodeError):
        algo = None
    if algo not in PANELS:
        raise CrowdplanError(f"{str(run_dir)!r} has no run.json naming one of {', '.join(PANELS)}; pass run folders")
    return algo


def figure4(
    groups: Mapping[str, Sequence[str | Path]],
    path: str | Path | None = None,
    *,
    window: int = 100,
    tolerance: float = 0.1,
    width_in: float = 12.0,
    height_in: float = 3.6,
    dpi: int = 90,
) -> tuple[object, list[GroupCurve]]:
    """Draw the three panels from run folders grouped by training distribution.

    Args:
        groups: distribution name -> training-run folders (any mix of methods and seeds).
        path: where to save the PNG (None: do not save).
        window: moving-average window in episodes.
        tolerance: convergence band as a fraction of the mean curve's range.

    Returns:
        ``(figure, [GroupCurve per (method, distribution) with runs])``.
    """
    fig = new_figure(width_in, height_in, dpi)
    axes = {algo: fig.add_subplot(1, 3, i + 1) for i, algo in enumerate(PANELS)}
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.15, top=0.88, wspace=0.25)
    out: list[GroupCurve] = []
    for k, (dist, dirs) in enumerate(groups.items()):
        by_algo: dict[str, list] = {}
        for d in dirs:
            by_algo.setdefault(run_algo(Path(d)), []).append(load_run(d))
        for algo, runs in by_algo.items():
            n = min(len(r.reward) for r in runs)
            curves = np.stack([moving_average(r.reward, window)[:n] for r in runs])
            mean, ep = curves.mean(axis=0), np.arange(1, n + 1)
            conv = convergence_episode(mean, ep, tolerance, hold=min(window, n))
            ax, color = axes[algo], f"C{k % 10}"
            ax.plot(
                ep, mean, color=color, linewidth=1.5, label=f"{dist} ({len(runs)} seed{'s' if len(runs) > 1 else ''})"
            )
            if len(runs) > 1:
                ax.fill_between(ep, curves.min(axis=0), curves.max(axis=0), color=color, alpha=0.15, linewidth=0)
            if conv is not None:
                ax.axvline(conv, color=color, linestyle=":", linewidth=1.2)
            out.append(GroupCurve(algo, dist, len(runs), n, float(mean[-1]), conv, PAPER_CONVERGENCE[algo]))
    for algo, ax in axes.items():
        ax.set_title(f"{PANELS[algo]} (paper: ~{PAPER_CONVERGENCE[algo]})", fontsize="medium")
        ax.set_xlabel("episode")
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(loc="lower right", fontsize=8)
    axes["dvl"].set_ylabel(f"average reward (MA {window})")
    save_figure(fig, path)
    return fig, out


def markdown_table(curves: Sequence[GroupCurve]) -> str:
    """The figure's numbers as a markdown table, the highest-ending curve marked."""
    if not curves:
        raise CrowdplanError("no curves to tabulate; pass run folders with metrics.jsonl")
    best = max(curves, key=lambda c: c.final_reward_ma)
    lines = [
        "| method | training distribution | seeds | episodes | final reward (MA) | convergence episode | paper |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in curves:
        conv = "-" if c.convergence_episode is None else str(c.convergence_episode)
        mark = " (highest)" if c is best else ""
        lines.append(
            f"| {PANELS[c.algo]} | {c.distribution} | {c.seeds} | {c.episodes} | {c.final_reward_ma:.3f}{mark} "
            f"| {conv} | ~{c.paper_convergence} |"
        )
    return "\n".join(lines) + "\n"
