"""Colours, figure creation and saving shared by every figure, so all of them look alike."""

from __future__ import annotations

import dataclasses
import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from crowdplan.rollout import EpisodeRecord
from crowdplan.types import H_PX, H_PY, H_RADIUS, R_GX, R_GY, R_PX, R_PY, R_RADIUS, Outcome

ROBOT_COLOR = "gold"  # the paper's Figure 5 draws the robot in yellow
ROBOT_EDGE = "darkgoldenrod"
GOAL_COLOR = "red"
OUTCOME_COLORS = {Outcome.SUCCESS: "tab:green", Outcome.COLLISION: "tab:red", Outcome.TIMEOUT: "tab:orange"}
# Human colours: a qualitative palette without yellow, so no human is mistaken for the robot.
_HUMAN_PALETTE = (
    "tab:blue",
    "tab:red",
    "tab:green",
    "tab:purple",
    "tab:cyan",
    "tab:pink",
    "tab:brown",
    "tab:gray",
    "navy",
    "teal",
    "darkorange",
    "olive",
    "crimson",
    "indigo",
    "slategray",
    "lime",
)


def human_color(i: int) -> str:
    """Colour of human ``i`` (cycles past 16 humans)."""
    return _HUMAN_PALETTE[i % len(_HUMAN_PALETTE)]


# Training runs: one colour per algorithm in every figure (the report's curves and figures/figure4_*.png
# list the same runs in different orders, so a colour taken from the position would change between them).
RUN_COLORS = {
    "dvl": "tab:blue",
    "a2cmp": "tab:orange",
    "a2cmp_noil": "tab:green",
    "sarl": "tab:purple",
    "a2cmp_attention": "tab:brown",
}
_RUN_SPARE = ("tab:red", "tab:pink", "tab:gray", "tab:olive", "tab:cyan")


def run_colors(labels: Sequence[str]) -> list[str]:
    """Colour of each run: its algorithm's fixed colour; repeats and unknown labels take spare ones in turn."""
    out: list[str] = []
    spare = [c for c in (*_RUN_SPARE, *RUN_COLORS.values()) if c not in {RUN_COLORS.get(lab) for lab in labels}]
    spare = spare or list(_RUN_SPARE)
    for label in labels:
        fixed = RUN_COLORS.get(label)
        if fixed is not None and fixed not in out:
            out.append(fixed)
        else:
            out.append(spare[sum(c in spare for c in out) % len(spare)])
    return out


def new_figure(width_in: float, height_in: float, dpi: int):
    """A pyplot-free Figure; saved at its own dpi it is exactly ``width_in*dpi x height_in*dpi`` pixels."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), dpi=dpi)


def save_figure(fig, path: str | Path | None) -> Path | None:
    """Save at the figure's dpi without a tight bounding box, so the pixel size is predictable."""
    if path is None:
        return None
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=fig.dpi, facecolor="white")
    return path


def figure_png(fig) -> bytes:
    """The figure as PNG bytes (for embedding in the report)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fig.dpi, facecolor="white")
    return buf.getvalue()


def figure_rgb(fig) -> np.ndarray:
    """Render with Agg and return the (H, W, 3) uint8 image (animation frames)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def shown(record: EpisodeRecord) -> EpisodeRecord:
    """The record as drawn: a pedestrian absent from a replayed scene (radius < 0) has no position then.

    Its rows become NaN, which matplotlib leaves out, with radius 0; a slot never
    filled has no goal either. The record itself is left as it is.
    """
    absent = np.asarray(record.humans[..., H_RADIUS] < 0)
    if not absent.any():
        return record
    humans = record.humans.copy()
    humans[absent] = np.nan
    humans[..., H_RADIUS] = np.where(absent, 0.0, record.humans[..., H_RADIUS])
    never = np.asarray(absent.all(axis=0))  # slots no pedestrian of the window fills
    goals = np.where(never[:, None], np.nan, record.human_goals)
    return dataclasses.replace(record, humans=humans, human_goals=goals)


def world_bounds(records: Sequence[EpisodeRecord], margin_m: float = 0.6) -> tuple[float, float, float, float]:
    """A square (xmin, xmax, ymin, ymax) holding every agent, start and goal of the episodes."""
    pts = []
    records = [shown(r) for r in records]
    for r in records:
        pts += [r.robot[:, [R_PX, R_PY]], r.robot[:1, [R_GX, R_GY]], r.human_goals.reshape(-1, 2)]
        pts.append(r.humans[..., [H_PX, H_PY]].reshape(-1, 2))
        pts.append(r.obstacle_segments.reshape(-1, 2))
    xy = np.concatenate(pts)
    xy = xy[np.isfinite(xy).all(axis=1)]
    rad = max(max(float(r.robot[0, R_RADIUS]), float(r.humans[..., H_RADIUS].max(initial=0))) for r in records)
    lo, hi = xy.min(axis=0) - rad - margin_m, xy.max(axis=0) + rad + margin_m
    centre, half = (lo + hi) / 2, float((hi - lo).max()) / 2
    return centre[0] - half, centre[0] + half, centre[1] - half, centre[1] + half


def draw_goal(ax, xy, markersize: float, label: str | None = None) -> None:
    """The robot's goal as a red star, drawn the same in every figure and animation."""
    ax.plot(
        *xy,
        marker="*",
        markersize=markersize,
        color=GOAL_COLOR,
        markeredgecolor="black",
        markeredgewidth=0.5,
        linestyle="none",
        zorder=5,
        label=label,
    )


def draw_obstacles(ax, record: EpisodeRecord) -> None:
    """The record's static obstacles as thick dark edges (walls, pillar and table outlines)."""
    from matplotlib.collections import LineCollection

    if len(record.obstacle_segments):
        ax.add_collection(LineCollection(list(record.obstacle_segments), colors="#444444", linewidths=2.5, zorder=2.5))


def style_world_axes(ax, bounds: tuple[float, float, float, float], title: str | None = None) -> None:
    """Equal-aspect metric axes with a light grid."""
    ax.set_xlim(bounds[0], bounds[1])
    ax.set_ylim(bounds[2], bounds[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.25, linewidth=0.5)
    if title:
        ax.set_title(title, fontsize="medium")


def describe(record: EpisodeRecord) -> str:
    """``test case 7: success in 10.25 s`` (a panel title)."""
    c = record.case
    return f"{c.phase} case {c.index}: {record.outcome.name.lower()} at {record.time_s:.2f} s"


def collision_point(record: EpisodeRecord) -> np.ndarray | None:
    """Where the robot touched the nearest human at the end of a collision episode (None otherwise).

    The point lies on the segment between the two centres, split in proportion
    to the radii, i.e. where the two circles meet.
    """
    if record.outcome is not Outcome.COLLISION or record.humans.shape[1] == 0:
        return None
    robot = record.robot[-1, [R_PX, R_PY]]
    humans = record.humans[-1]
    gaps = np.linalg.norm(humans[:, [H_PX, H_PY]] - robot, axis=1) - humans[:, H_RADIUS] - record.robot[-1, R_RADIUS]
    gaps = np.where(np.isfinite(gaps) & (humans[:, H_RADIUS] >= 0), gaps, np.inf)  # only pedestrians present
    j = int(np.argmin(gaps))
    rr, rh = float(record.robot[-1, R_RADIUS]), float(humans[j, H_RADIUS])
    return robot + (humans[j, [H_PX, H_PY]] - robot) * rr / (rr + rh)
