"""Trajectory figures like the paper's Figure 5: every agent's circle at every time step.

The robot is yellow and each human has its own colour; circles are drawn to
scale at each step (fading in with time, so the direction of travel reads at a
glance), with the time written beside them every ``label_every`` steps. Starts
and goals are marked, and a collision is marked with a red X where the circles met.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from crowdplan.rollout import EpisodeRecord
from crowdplan.types import H_PX, H_PY, H_RADIUS, R_GX, R_GY, R_PX, R_PY, R_RADIUS
from crowdplan.visualization.common import (
    ROBOT_COLOR,
    ROBOT_EDGE,
    collision_point,
    describe,
    draw_goal,
    draw_obstacles,
    human_color,
    new_figure,
    save_figure,
    shown,
    style_world_axes,
    world_bounds,
)


def _circles(ax, xy: np.ndarray, radii: np.ndarray, face, edge, alphas: np.ndarray, zorder: float) -> None:
    """Circles of data-unit radii (EllipseCollection scales with the axes, unlike scatter markers)."""
    from matplotlib.collections import EllipseCollection
    from matplotlib.colors import to_rgba

    faces = np.array([to_rgba(face, a) for a in alphas])
    edges = np.array([to_rgba(edge, min(1.0, a + 0.2)) for a in alphas])
    coll = EllipseCollection(
        2 * radii,
        2 * radii,
        np.zeros_like(radii),
        units="xy",
        offsets=xy,
        offset_transform=ax.transData,
        facecolors=faces,
        edgecolors=edges,
        linewidths=0.6,
        zorder=zorder,
    )
    ax.add_collection(coll)


def _label_steps(xy: np.ndarray, radii: np.ndarray, every: int) -> list[int]:
    """Steps to write the time at: every ``every`` steps and the last, skipping any that would
    sit on the previous label (an agent waiting at its goal would otherwise stack labels)."""
    if not every:
        return []
    out: list[int] = []
    for k in [*range(0, len(xy), every), len(xy) - 1]:
        if not out or (k != out[-1] and np.linalg.norm(xy[k] - xy[out[-1]]) > radii[k]):
            out.append(k)
    return out


def draw_trajectories(
    ax,
    record: EpisodeRecord,
    *,
    label_every: int = 4,
    fade: bool = True,
    legend: bool = True,
    bounds: tuple[float, float, float, float] | None = None,
    title: str | None = None,
) -> None:
    """Draw one episode on ``ax``.

    Args:
        ax: matplotlib axes.
        record: the episode.
        label_every: write the time (s) beside every agent's circle each this many steps (0: no labels).
        fade: alpha grows with time from faint (start) to solid (end); otherwise a constant alpha.
        legend: add a small legend (robot, start, goal, collision).
        bounds: axes limits (xmin, xmax, ymin, ymax); fitted to the episode by default.
        title: panel title; :func:`~crowdplan.visualization.common.describe` of the record by default.
    """
    record = shown(record)
    steps = record.robot.shape[0]
    alphas = np.linspace(0.12, 0.85, steps) if fade else np.full(steps, 0.45)
    times = np.arange(steps) * record.time_step_s

    robot_xy = record.robot[:, [R_PX, R_PY]]
    agents = [(robot_xy, record.robot[:, R_RADIUS], ROBOT_COLOR, ROBOT_EDGE, 3.0)]
    for i in range(record.humans.shape[1]):
        c = human_color(i)
        agents.append((record.humans[:, i][:, [H_PX, H_PY]], record.humans[:, i, H_RADIUS], c, c, 2.0))
    for xy, radii, face, edge, z in agents:
        ax.plot(xy[:, 0], xy[:, 1], color=edge, linewidth=0.7, alpha=0.6, zorder=z - 0.5)
        _circles(ax, xy, radii, face, edge, alphas, z)
        for k in _label_steps(xy, radii, label_every):
            ax.annotate(f"{times[k]:.1f}", xy[k], fontsize=5.5, color="black", ha="center", va="center", zorder=4)

    for i in range(record.humans.shape[1]):
        g = record.human_goals[i]
        ax.plot(g[0], g[1], marker="+", color=human_color(i), markersize=6, alpha=0.8, zorder=2.5)
    ax.plot(*robot_xy[0], marker="o", markersize=5, color="black", linestyle="none", zorder=5, label="robot start")
    goal = record.robot[0, [R_GX, R_GY]]
    draw_goal(ax, goal, 12, label="robot goal")
    hit = collision_point(record)
    if hit is not None:
        ax.plot(
            *hit,
            marker="X",
            markersize=13,
            color="red",
            markeredgecolor="black",
            markeredgewidth=0.6,
            linestyle="none",
            zorder=6,
            label="collision",
        )
    ax.plot(
        [], [], marker="o", markersize=7, color=ROBOT_COLOR, markeredgecolor=ROBOT_EDGE, linestyle="none", label="robot"
    )
    draw_obstacles(ax, record)
    style_world_axes(ax, bounds or world_bounds([record]), describe(record) if title is None else title)
    if legend:
        ax.legend(loc="upper right", fontsize=6, framealpha=0.8, markerscale=0.7)


def trajectory_figure(
    record: EpisodeRecord,
    path: str | Path | None = None,
    *,
    size_in: float = 6.0,
    dpi: int = 100,
    label_every: int = 4,
    fade: bool = True,
):
    """One episode as a square figure of ``size_in * dpi`` pixels; saved to ``path`` when given."""
    fig = new_figure(size_in, size_in, dpi)
    ax = fig.add_subplot(1, 1, 1)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.09, top=0.93)
    draw_trajectories(ax, record, label_every=label_every, fade=fade)
    save_figure(fig, path)
    return fig


def trajectory_grid(
    records: Sequence[EpisodeRecord],
    path: str | Path | None = None,
    *,
    cols: int | None = None,
    panel_in: float = 4.0,
    dpi: int = 100,
    label_every: int = 4,
    fade: bool = True,
    titles: Sequence[str] | None = None,
    shared_bounds: bool = True,
    progress: bool = False,
):
    """Several episodes side by side (the paper shows four), ``cols`` per row (2 for four cases).

    The figure is ``cols * panel_in`` by ``rows * panel_in`` inches. With
    ``shared_bounds`` every panel has the same limits, so panels compare at equal scale.
    """
    if not records:
        from crowdplan.errors import CrowdplanError

        raise CrowdplanError("no episodes to draw; pass at least one case")
    n = len(records)
    cols = cols or (2 if n == 4 else min(n, 3))
    rows = math.ceil(n / cols)
    fig = new_figure(cols * panel_in, rows * panel_in, dpi)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.07, top=0.95, wspace=0.25, hspace=0.3)
    bounds = world_bounds(records) if shared_bounds else None
    items = enumerate(records)
    if progress:
        from tqdm import tqdm

        items = tqdm(items, total=n, desc="trajectories", unit="ep", leave=False)
    for k, rec in items:
        ax = fig.add_subplot(rows, cols, k + 1)
        draw_trajectories(
            ax,
            rec,
            label_every=label_every,
            fade=fade,
            legend=k == 0,
            bounds=bounds,
            title=None if titles is None else titles[k],
        )
    save_figure(fig, path)
    return fig
