"""The frames of a recorded episode's animation (written to GIF or MP4 by :mod:`.video`).

Each frame shows the agents as circles with their true radii, velocity arrows
(the displacement over ``arrow_s`` seconds at the current velocity), goals,
trails, the time and, at the end, the outcome. When the policy recorded them,
the frame also shows

* ``action_probs`` or ``action_values`` (T, 81): a polar heat map of the action
  set (ring = speed, angle = heading in the world frame, centre disc = stop),
  with the action taken circled;
* ``attention`` (T, N): each human's weight written beside it, and its opacity
  scaled by the weight.

Frames are rendered by Agg.
"""

from __future__ import annotations

import numpy as np

from crowdplan.envs.actions import ActionSet
from crowdplan.errors import CrowdplanError
from crowdplan.rollout import EpisodeRecord
from crowdplan.types import H_PX, H_PY, H_RADIUS, H_VX, H_VY, R_GX, R_GY, R_PX, R_PY, R_RADIUS, R_VX, R_VY
from crowdplan.visualization.common import (
    OUTCOME_COLORS,
    ROBOT_COLOR,
    ROBOT_EDGE,
    collision_point,
    draw_goal,
    draw_obstacles,
    figure_rgb,
    human_color,
    new_figure,
    shown,
    style_world_axes,
    world_bounds,
)

OVERLAY_KEYS = ("action_probs", "action_values")


def pick_overlay(record: EpisodeRecord, overlay: str | None, actions: ActionSet) -> str | None:
    """The extras key to draw as the action heat map: ``"auto"`` takes probabilities, then values, if present."""
    if overlay in (None, "none"):
        return None
    keys = OVERLAY_KEYS if overlay == "auto" else (overlay,)
    for key in keys:
        value = record.extras.get(key)
        if value is not None and value.ndim == 2 and value.shape[1] == actions.n and len(value) == record.steps:
            return key
        if value is not None and overlay != "auto":
            raise CrowdplanError(
                f"extras[{key!r}] has shape {value.shape}; the overlay needs ({record.steps}, {actions.n})"
            )
    if overlay != "auto":
        raise CrowdplanError(f"the record has no extras[{overlay!r}]; it has {sorted(record.extras) or 'no extras'}")
    return None


def heading_edges(headings: np.ndarray) -> np.ndarray:
    """Cell edges halfway between the action set's own headings.

    Why not ``2 pi / n`` apart: a unicycle's headings are turns spread over +- max_turn
    (6 degrees apart by default), so cells that wide were drawn about 11 degrees off.
    """
    h = np.asarray(headings, dtype=float)
    if len(h) == 1:
        return np.array([h[0] - np.pi, h[0] + np.pi])
    mid = (h[:-1] + h[1:]) / 2
    return np.concatenate([[h[0] - (h[1] - h[0]) / 2], mid, [h[-1] + (h[-1] - h[-2]) / 2]])


def _ring_edges(values: np.ndarray) -> np.ndarray:
    """Cell edges centred on each speed (the first cell starts halfway to zero, leaving a disc for "stop")."""
    last = values[-1] + ((values[-1] - values[-2]) / 2 if len(values) > 1 else values[-1] / 2)
    return np.concatenate([[values[0] / 2], (values[:-1] + values[1:]) / 2, [last]])


class EpisodeFrames:
    """One episode's animation figure; ``render(k)`` moves its artists to step k (faster than redrawing).

    :mod:`.video` picks the steps and writes the frames.
    """

    def __init__(
        self,
        record: EpisodeRecord,
        *,
        size_in: float,
        dpi: int,
        overlay: str | None,
        actions: ActionSet,
        trail_steps: int | None,
        arrow_s: float,
        title: str | None,
    ) -> None:
        from matplotlib.collections import EllipseCollection

        record = shown(record)
        self.rec, self.overlay, self.actions = record, overlay, actions
        self.trail_steps, self.arrow_s = trail_steps, arrow_s
        n = record.humans.shape[1]
        width = size_in * (1.62 if overlay else 1.0)
        self.fig = new_figure(width, size_in, dpi)
        right = 1 / 1.62 if overlay else 1.0
        self.ax = self.fig.add_axes((0.12 * right, 0.1, 0.85 * right, 0.83))
        style_world_axes(self.ax, world_bounds([record]), title)
        draw_obstacles(self.ax, record)
        self.colors = [ROBOT_COLOR] + [human_color(i) for i in range(n)]
        edges = [ROBOT_EDGE] + [human_color(i) for i in range(n)]
        for i in range(n):
            self.ax.plot(*record.human_goals[i], marker="+", markersize=8, color=human_color(i), alpha=0.8)
        draw_goal(self.ax, record.robot[0, [R_GX, R_GY]], 14)
        self.trails = [self.ax.plot([], [], color=e, linewidth=1.0, alpha=0.6)[0] for e in edges]
        radii = np.concatenate([record.robot[:1, R_RADIUS], record.humans[0, :, H_RADIUS]])
        self.circles = EllipseCollection(
            2 * radii,
            2 * radii,
            np.zeros_like(radii),
            units="xy",
            offsets=np.zeros((n + 1, 2)),
            offset_transform=self.ax.transData,
            edgecolors=edges,
            linewidths=1.0,
            zorder=3,
        )
        self.ax.add_collection(self.circles)
        self.arrows = self.ax.quiver(
            np.zeros(n + 1),
            np.zeros(n + 1),
            np.zeros(n + 1),
            np.zeros(n + 1),
            angles="xy",
            scale_units="xy",
            scale=1.0,
            width=0.004,
            color="black",
            zorder=4,
        )
        self.labels = [self.ax.text(0, 0, "", fontsize=7, ha="center", va="bottom", zorder=5) for _ in range(n)]
        self.clock = self.ax.text(
            0.02,
            0.97,
            "",
            transform=self.ax.transAxes,
            va="top",
            fontsize=9,
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"},
        )
        self.result = self.ax.text(
            0.98,
            0.97,
            "",
            transform=self.ax.transAxes,
            ha="right",
            va="top",
            fontsize=11,
            fontweight="bold",
            zorder=6,
            bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "none"},
        )
        self.hit = self.ax.plot(
            [],
            [],
            marker="X",
            markersize=12,
            color="red",
            markeredgecolor="black",
            markeredgewidth=0.6,
            linestyle="none",
            zorder=7,
        )[0]
        if overlay:
            self._init_overlay(right)

    def _init_overlay(self, left: float) -> None:
        a = self.actions
        self.pax = self.fig.add_axes((left + 0.05, 0.2, 0.28, 0.58), projection="polar")
        theta = heading_edges(a.headings)
        r = _ring_edges(a.speed_fractions)
        shape = (len(a.speed_fractions), len(a.headings))
        self.mesh = self.pax.pcolormesh(theta, r, np.zeros(shape), cmap="viridis", shading="flat")
        # The stop disc is one value drawn as 32 sectors: a single 2*pi cell degenerates and is not filled.
        self.stop = self.pax.pcolormesh(
            np.linspace(0, 2 * np.pi, 33), [0, r[0]], np.zeros((1, 32)), cmap="viridis", shading="flat"
        )
        self.chosen = self.pax.plot(
            [],
            [],
            marker="o",
            markersize=9,
            markerfacecolor="none",
            markeredgecolor="red",
            markeredgewidth=2,
            linestyle="none",
        )[0]
        self.pax.set_ylim(0, r[-1])
        self.pax.set_yticks(a.speed_fractions)
        self.pax.set_yticklabels([])
        self.pax.tick_params(labelsize=6)
        self.ptitle = self.fig.text(left + 0.19, 0.9, "", ha="center", fontsize=8)
        self.fig.text(
            left + 0.19,
            0.06,
            "ring: speed / v_pref; angle: heading\ncentre: stop; red: action taken",
            ha="center",
            fontsize=6.5,
            color="dimgray",
        )

    def render(self, k: int) -> np.ndarray:
        rec = self.rec
        d = min(k, rec.steps - 1)  # the decision taken in state k (the last state has none; show the last)
        pos = np.concatenate([rec.robot[k : k + 1, [R_PX, R_PY]], rec.humans[k][:, [H_PX, H_PY]]])
        vel = np.concatenate([rec.robot[k : k + 1, [R_VX, R_VY]], rec.humans[k][:, [H_VX, H_VY]]])
        alpha = np.full(len(pos), 0.75)
        att = rec.extras.get("attention")
        if att is not None and rec.steps and att.shape[-1] == len(pos) - 1:
            w = np.asarray(att[d], dtype=float)
            alpha[1:] = 0.15 + 0.8 * w / max(float(w.max()), 1e-12)
            for i, label in enumerate(self.labels):
                label.set_text(f"{w[i]:.2f}")
                label.set_position((pos[i + 1, 0], pos[i + 1, 1] + rec.humans[k, i, H_RADIUS] + 0.05))
        from matplotlib.colors import to_rgba

        self.circles.set_offsets(pos)
        self.circles.set_facecolor([to_rgba(c, a) for c, a in zip(self.colors, alpha, strict=True)])
        self.arrows.set_offsets(pos)
        self.arrows.set_UVC(vel[:, 0] * self.arrow_s, vel[:, 1] * self.arrow_s)
        lo = 0 if self.trail_steps is None else max(0, k - self.trail_steps)
        paths = [rec.robot[lo : k + 1][:, [R_PX, R_PY]]] + [
            rec.humans[lo : k + 1, i][:, [H_PX, H_PY]] for i in range(rec.humans.shape[1])
        ]
        for line, xy in zip(self.trails, paths, strict=True):
            line.set_data(xy[:, 0], xy[:, 1])
        self.clock.set_text(f"t = {k * rec.time_step_s:5.2f} s")
        last = k == rec.robot.shape[0] - 1
        self.result.set_text(f"{rec.outcome.name.lower()} at {rec.time_s:.2f} s" if last else "")
        self.result.set_color(OUTCOME_COLORS.get(rec.outcome, "black"))
        hit = collision_point(rec) if last else None
        self.hit.set_data(*(([hit[0]], [hit[1]]) if hit is not None else ([], [])))
        if self.overlay and rec.steps:
            self._render_overlay(d, self.overlay)
        return figure_rgb(self.fig)

    def _render_overlay(self, d: int, overlay: str) -> None:
        a, v = self.actions, np.asarray(self.rec.extras[overlay][d], dtype=np.float64)
        lo, hi = (0.0, float(v.max())) if overlay == "action_probs" else (float(v.min()), float(v.max()))
        hi = hi if hi > lo else lo + 1e-9
        self.mesh.set_array(v[1:].reshape(len(a.headings), len(a.speed_fractions)).T.ravel())
        # Policies whose labels are relative to a rotating frame (A2CMP's goal frame) record its angle.
        frame = self.rec.extras.get("action_frame_rad")
        self.pax.set_theta_offset(float(frame[d]) if frame is not None else 0.0)
        self.stop.set_array(np.full(32, v[0]))
        for m in (self.mesh, self.stop):
            m.set_clim(lo, hi)
        idx = int(self.rec.action_index[d])
        if idx > 0:
            h, s = divmod(idx - 1, len(a.speed_fractions))
            self.chosen.set_data([a.headings[h]], [a.speed_fractions[s]])
        else:
            self.chosen.set_data([0.0] if idx == 0 else [], [0.0] if idx == 0 else [])
        name = "probability" if overlay == "action_probs" else "value"
        self.ptitle.set_text(f"action {name}: {lo:.3g} .. {hi:.3g}")
