"""Scenario figures like the paper's Figures 1 and 3: the crossing area, where everyone starts and where they head.

Drawn from the first state of a record, so the figure shows exactly the crowd an
evaluated case used (test case 7 is the same crowd for every policy).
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
    draw_goal,
    draw_obstacles,
    human_color,
    new_figure,
    save_figure,
    shown,
    style_world_axes,
)


def draw_scenario(
    ax,
    record: EpisodeRecord,
    *,
    scenario: str = "circle_crossing",
    size_m: float | None = None,
    title: str | None = None,
) -> None:
    """Draw the area, the agents at their starts (to scale) and dashed lines to their goals.

    Args:
        ax: matplotlib axes.
        record: the episode; only its initial state and goals are used.
        scenario: ``circle_crossing`` (draws the circle) or ``square_crossing`` (draws the square).
        size_m: circle radius or square width; by default the robot's distance from the
            origin (it starts on the circle) or the extent of the starts and goals.
    """
    from matplotlib.patches import Circle, FancyArrowPatch, Rectangle

    record = shown(record)
    robot = record.robot[0]
    humans = record.humans[0]
    start, goal = robot[[R_PX, R_PY]], robot[[R_GX, R_GY]]
    pts = np.concatenate([[start, goal], humans[:, [H_PX, H_PY]], record.human_goals.reshape(-1, 2)])
    pts = pts[np.isfinite(pts).all(axis=1)]  # a replayed scene's absent pedestrians have no position
    if scenario == "square_crossing":
        width = size_m or 2 * float(np.abs(pts).max())
        ax.add_patch(Rectangle((-width / 2, -width / 2), width, width, fill=False, linestyle="--", color="gray"))
        half = width / 2
    else:
        radius = size_m or float(np.linalg.norm(start))
        ax.add_patch(Circle((0, 0), radius, fill=False, linestyle="--", color="gray", linewidth=1.0))
        half = radius
    half = max(half, float(np.abs(pts).max())) + 1.0

    def agent(xy, goal_xy, r, face, edge, text):
        ax.add_patch(Circle(xy, r, facecolor=face, edgecolor=edge, alpha=0.85, zorder=3))
        ax.add_patch(
            FancyArrowPatch(
                xy,
                goal_xy,
                arrowstyle="-|>",
                mutation_scale=9,
                linestyle=(0, (4, 3)),
                color=edge,
                alpha=0.7,
                shrinkA=r * 20,
                zorder=2,
            )
        )
        ax.annotate(text, xy, fontsize=7, ha="center", va="center", zorder=4)

    draw_obstacles(ax, record)
    agent(start, goal, float(robot[R_RADIUS]), ROBOT_COLOR, ROBOT_EDGE, "R")
    draw_goal(ax, goal, 13, label="robot goal")
    for i in range(humans.shape[0]):
        if not np.isfinite(humans[i, [H_PX, H_PY]]).all():
            continue  # not yet in the scene
        c = human_color(i)
        agent(humans[i, [H_PX, H_PY]], record.human_goals[i], float(humans[i, H_RADIUS]), c, c, f"{i + 1}")
        ax.plot(*record.human_goals[i], marker="+", markersize=8, color=c, zorder=4)
    ax.plot(
        [],
        [],
        marker="o",
        markersize=8,
        color=ROBOT_COLOR,
        markeredgecolor=ROBOT_EDGE,
        linestyle="none",
        label="robot (R)",
    )
    ax.plot([], [], marker="+", markersize=8, color="gray", linestyle="none", label="human goals")
    n = humans.shape[0]
    default = f"{scenario.replace('_', ' ')}, {n} humans ({record.case.phase} case {record.case.index})"
    style_world_axes(ax, (-half, half, -half, half), default if title is None else title)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.85)


def scenario_figure(
    record: EpisodeRecord,
    path: str | Path | None = None,
    *,
    scenario: str = "circle_crossing",
    size_m: float | None = None,
    size_in: float = 5.0,
    dpi: int = 100,
):
    """The scenario of one case as a square figure of ``size_in * dpi`` pixels; saved to ``path`` when given."""
    fig = new_figure(size_in, size_in, dpi)
    ax = fig.add_subplot(1, 1, 1)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.1, top=0.93)
    draw_scenario(ax, record, scenario=scenario, size_m=size_m)
    save_figure(fig, path)
    return fig


def scenario_grid(
    records: Sequence[EpisodeRecord],
    path: str | Path | None = None,
    *,
    cols: int | None = None,
    scenario: str = "circle_crossing",
    size_m: float | None = None,
    panel_in: float = 4.0,
    dpi: int = 100,
):
    """The scenarios of several cases side by side, ``cols`` per row."""
    n = len(records)
    cols = cols or (2 if n == 4 else min(max(n, 1), 3))
    rows = max(1, math.ceil(n / cols))
    fig = new_figure(cols * panel_in, rows * panel_in, dpi)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.07, top=0.95, wspace=0.25, hspace=0.3)
    for k, rec in enumerate(records):
        draw_scenario(fig.add_subplot(rows, cols, k + 1), rec, scenario=scenario, size_m=size_m)
    save_figure(fig, path)
    return fig
