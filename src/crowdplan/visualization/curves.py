"""Training curves like the paper's Figure 4, from run folders' ``metrics.jsonl``, and a convergence episode.

The paper judges training by when the reward curve settles ("A2CMP converges
near 4000 episodes"). To make that a number rather than an impression, the
criterion is stated and testable: see :func:`convergence_episode`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crowdplan.errors import CrowdplanError
from crowdplan.training.logs import check_episode_order
from crowdplan.visualization.common import new_figure, run_colors, save_figure


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over the last ``window`` points (fewer at the start, so the curve starts at episode 1)."""
    x = np.asarray(x, dtype=float)
    if window < 1:
        raise CrowdplanError(f"moving-average window must be at least 1, got {window}")
    c = np.concatenate([[0.0], np.cumsum(x)])
    i = np.arange(1, len(x) + 1)
    lo = np.maximum(i - window, 0)
    return (c[i] - c[lo]) / (i - lo)


def convergence_episode(
    smoothed: np.ndarray, episodes: np.ndarray | None = None, tolerance: float = 0.1, hold: int = 1
) -> int | None:
    """First episode after which the smoothed curve stays near its final value.

    Criterion: let F be the last value of the smoothed curve and
    ``band = tolerance * (max - min)`` of the smoothed curve. The convergence
    episode is the first episode e such that every later smoothed value lies
    within ``band`` of F. The band is a fraction of the curve's *range*, not of
    |F|: rewards here cross zero (collisions cost -0.25, success pays +1), so a
    band relative to |F| would shrink to nothing for a final value near zero.
    The default 10% (not 5%) is because a 100-episode average of rewards whose
    outcomes differ by 1.25 wanders by about 5% of its range even on a plateau.

    Args:
        smoothed: the smoothed curve (e.g. :func:`moving_average` of rewards).
        episodes: episode numbers of the points (1, 2, ... by default).
        tolerance: the band as a fraction of the curve's range (0.1 = 10%).
        hold: the curve must stay in the band for at least this many points
            (e.g. one averaging window), else it has not been seen to converge: None.

    Returns:
        The episode number, or None for an empty curve or one that has not held for ``hold`` points.
    """
    y = np.asarray(smoothed, dtype=float)
    if y.size == 0:
        return None
    ep = np.arange(1, y.size + 1) if episodes is None else np.asarray(episodes)
    band = tolerance * float(y.max() - y.min())
    outside = np.abs(y - y[-1]) > band + 1e-12
    first = int(np.flatnonzero(outside)[-1]) + 1 if outside.any() else 0
    if y.size - first < hold:
        return None
    return int(ep[first])


def level_episode(smoothed: np.ndarray, level: float, episodes: np.ndarray | None = None) -> int | None:
    """First episode at which the smoothed curve reaches ``level`` (None if it never does).

    With one ``level`` shared by the runs compared, this answers "which converges in
    fewer episodes" without calling a flat, failing curve converged: a run that never
    learns never reaches the level. See :func:`shared_level`.
    """
    y = np.asarray(smoothed, dtype=float)
    ep = np.arange(1, y.size + 1) if episodes is None else np.asarray(episodes)
    hit = np.flatnonzero(y >= level)
    return int(ep[hit[0]]) if hit.size else None


def shared_level(finals: Sequence[float], starts: Sequence[float], fraction: float = 0.9) -> float:
    """The level runs are compared at: ``fraction`` of the way from the lowest start to the best final value."""
    lo, hi = float(min(starts)), float(max(finals))
    return lo + fraction * (hi - lo)


@dataclass
class RunCurves:
    """The per-episode series of one training run."""

    label: str
    run_dir: Path
    episode: np.ndarray
    reward: np.ndarray
    outcome: np.ndarray  # "success" | "collision" | "timeout"
    validation: list[dict]


@dataclass
class CurveSummary:
    """What the plot shows of one run, as numbers (the report prints these)."""

    label: str
    episodes: int
    final_reward_ma: float
    final_success_rate: float
    final_collision_rate: float
    convergence_episode: int | None
    level_episode: int | None = None  # first episode reaching the level shared by the runs compared
    level: float | None = None


def load_run(run_dir: str | Path, label: str | None = None) -> RunCurves:
    """Read ``metrics.jsonl`` (and ``validation.jsonl`` if present) of a training run folder."""
    run_dir = Path(run_dir)
    path = run_dir / "metrics.jsonl"
    if not path.is_file():
        raise CrowdplanError(
            f"{str(run_dir)!r} has no metrics.jsonl; pass a training run folder (or a reproduce folder)"
        )
    rows = _read_jsonl(path)
    if not rows:
        raise CrowdplanError(f"{str(path)!r} holds no episodes yet")
    check_episode_order(rows, path)  # two writers or a merged log: the curve would be a lie
    try:
        episode = np.array([int(r["episode"]) for r in rows])
        reward = np.array([float(r["reward"]) for r in rows])
        outcome = np.array([str(r["outcome"]) for r in rows])
    except (KeyError, TypeError, ValueError) as err:
        raise CrowdplanError(f"{str(path)!r}: every line needs episode, reward and outcome ({err})") from None
    val_path = run_dir / "validation.jsonl"
    validation = _read_jsonl(val_path) if val_path.is_file() else []
    if label is None:
        label = run_dir.name
        info = run_dir / "run.json"
        if info.is_file():
            try:
                label = str(json.loads(info.read_text()).get("algo") or label)
            except json.JSONDecodeError:
                pass
    return RunCurves(label, run_dir, episode, reward, outcome, validation)


def _read_jsonl(path: Path) -> list[dict]:
    rows = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if line.strip():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                raise CrowdplanError(f"{str(path)!r} line {n} is not JSON") from None
    return rows


def find_runs(paths: Sequence[str | Path]) -> list[Path]:
    """Training-run folders among ``paths``: a folder with metrics.jsonl, or the sub-runs of a reproduce folder."""
    out: list[Path] = []
    for p in map(Path, paths):
        if (p / "metrics.jsonl").is_file():
            out.append(p)
            continue
        subs = sorted(d for d in p.iterdir() if (d / "metrics.jsonl").is_file()) if p.is_dir() else []
        if not subs:
            raise CrowdplanError(f"{str(p)!r} is not a training run folder (no metrics.jsonl in it or its sub-folders)")
        out.extend(subs)
    return out


def plot_training_curves(
    run_dirs: Sequence[str | Path],
    path: str | Path,
    *,
    window: int = 100,
    tolerance: float = 0.1,
    labels: Sequence[str] | None = None,
    width_in: float = 8.0,
    height_in: float = 8.0,
    dpi: int = 100,
) -> list[CurveSummary]:
    """Write the training-curve figure to ``path`` and return one :class:`CurveSummary` per run.

    See :func:`training_curves_figure` for the panels and arguments.
    """
    fig, summaries = training_curves_figure(
        run_dirs, window=window, tolerance=tolerance, labels=labels, width_in=width_in, height_in=height_in, dpi=dpi
    )
    save_figure(fig, path)
    return summaries


def training_curves_figure(
    run_dirs: Sequence[str | Path],
    *,
    window: int = 100,
    tolerance: float = 0.1,
    labels: Sequence[str] | None = None,
    width_in: float = 8.0,
    height_in: float = 8.0,
    dpi: int = 100,
):
    """Reward per episode with its moving average, and rolling success and collision rates, runs overlaid.

    Each run's convergence episode (:func:`convergence_episode` of the reward's
    moving average, holding for one window) is drawn as a dotted line; each
    summary also gives the first episode at which the average reaches the
    level shared by all the runs drawn (:func:`shared_level`).

    Args:
        run_dirs: training-run folders, or reproduce folders (their sub-runs are used).
        window: moving-average window in episodes (reward and rates).
        tolerance: convergence band as a fraction of the smoothed reward's range.
        labels: legend labels, one per run (default: run.json's ``algo``, else the folder name).

    Returns:
        ``(figure, [CurveSummary per run])``.
    """
    runs = [load_run(d, None if labels is None else labels[i]) for i, d in enumerate(find_runs(run_dirs))]
    colors = run_colors([r.label for r in runs])  # by algorithm, before labels gain their folder names
    seen: dict[str, int] = {}
    for r in runs:  # two runs of the same algorithm: tell them apart by folder
        seen[r.label] = seen.get(r.label, 0) + 1
    for r in runs:
        if seen[r.label] > 1:
            r.label = f"{r.label} ({r.run_dir.name})"
    fig = new_figure(width_in, height_in, dpi)
    axes = [fig.add_subplot(3, 1, i + 1) for i in range(3)]
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.07, top=0.95, hspace=0.35)
    summaries = []
    averages = [moving_average(run.reward, window) for run in runs]
    level = shared_level([ma[-1] for ma in averages], [ma[0] for ma in averages]) if averages else 0.0  # 0: no runs
    for k, run in enumerate(runs):
        color = colors[k]
        ma = averages[k]
        success = moving_average(run.outcome == "success", window)
        collision = moving_average(run.outcome == "collision", window)
        conv = convergence_episode(ma, run.episode, tolerance, hold=min(window, len(ma)))
        axes[0].plot(run.episode, run.reward, ".", color=color, alpha=0.08, markersize=1.5)  # raw: dots, not a band
        axes[0].plot(run.episode, ma, color=color, linewidth=1.6, label=run.label)
        axes[1].plot(run.episode, success, color=color, linewidth=1.4, label=run.label)
        axes[2].plot(run.episode, collision, color=color, linewidth=1.4, label=run.label)
        val = [v for v in run.validation if "episode" in v and "success_rate" in v]
        if val:
            axes[1].plot(
                [v["episode"] for v in val],
                [v["success_rate"] for v in val],
                "o",
                color=color,
                markersize=4,
                markeredgecolor="black",
                markeredgewidth=0.4,
            )
        if conv is not None:
            axes[0].axvline(conv, color=color, linestyle=":", linewidth=1.2)
        summaries.append(
            CurveSummary(
                run.label,
                int(len(run.episode)),
                float(ma[-1]),
                float(success[-1]),
                float(collision[-1]),
                conv,
                level_episode(ma, level, run.episode),
                level,
            )
        )
    axes[0].set_ylabel(f"reward (MA {window})")
    axes[0].set_title("training reward per episode; dotted: convergence episode", fontsize="medium")
    axes[1].set_ylabel("success rate")
    axes[1].set_title(f"success rate over the last {window} episodes (dots: validation)", fontsize="medium")
    axes[2].set_ylabel("collision rate")
    axes[2].set_title(f"collision rate over the last {window} episodes", fontsize="medium")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("episode")
    for ax in axes[1:]:
        ax.set_ylim(-0.03, 1.03)
    axes[0].legend(loc="lower right", fontsize=8)
    return fig, summaries
