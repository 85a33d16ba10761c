"""Drawing a live episode for ``render()``; matplotlib is imported only when a frame is first drawn.

Artists are built once and moved each frame, so rendering costs a canvas draw,
not a figure build. Recorded episodes are drawn by :mod:`crowdplan.visualization`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from gymnasium.error import DependencyNotInstalled

from crowdplan.config import SimConfig
from crowdplan.sim import CrowdState

if TYPE_CHECKING:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

ROBOT_COLOUR = "gold"
GOAL_COLOUR = "red"
FRAME_PX = 480
_DPI = 80


def _matplotlib():
    try:
        import matplotlib
        from matplotlib import patches
    except ImportError as err:
        raise DependencyNotInstalled(
            'rendering needs matplotlib; install it with `pip install matplotlib` (or `pip install "crowdplan"`)'
        ) from err
    return matplotlib, patches


def human_colours(n: int) -> np.ndarray:
    """n distinct RGBA colours that stay clear of the robot's yellow."""
    import matplotlib
    from matplotlib.colors import hsv_to_rgb

    if n <= 9:
        palette = matplotlib.colormaps["tab10"](np.arange(10))
        return np.delete(palette, 8, axis=0)[:n]  # tab10's olive is too close to the robot's yellow
    hue = (0.2 + 0.85 * np.arange(n) / n) % 1.0  # skips the orange-yellow hues 0.05-0.2
    rgb = hsv_to_rgb(np.stack([hue, np.full(n, 0.75), np.full(n, 0.9)], axis=1))
    return np.concatenate([rgb, np.ones((n, 1))], axis=1)


class CrowdRenderer:
    """Draws one slot of a :class:`CrowdState`: humans, robot (yellow), goals, the scene outline and the time.

    Args:
        sim_cfg: the world settings (scene size and shape).
        mode: ``"rgb_array"`` (an off-screen Agg canvas) or ``"human"`` (a pyplot window).
        fps: playback rate in human mode.
    """

    def __init__(self, sim_cfg: SimConfig, mode: str, fps: int = 4) -> None:
        _, patches = _matplotlib()
        self.mode, self.fps, self._patches = mode, fps, patches
        size = FRAME_PX / _DPI
        self._agg: FigureCanvasAgg | None = None  # the off-screen canvas of rgb_array mode
        if mode == "human":
            import matplotlib.pyplot as plt

            self._plt = plt  # plt.pause shows and refreshes the window; no global interactive mode
            self.fig = plt.figure(figsize=(size, size), dpi=_DPI)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self.fig = Figure(figsize=(size, size), dpi=_DPI)
            self._agg = FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_axes((0.08, 0.08, 0.88, 0.88))
        self._build(sim_cfg)

    def _build(self, cfg: SimConfig) -> None:
        ax, p = self.ax, self._patches
        if cfg.scenario == "square_crossing":
            half = cfg.square_width_m / 2
            ax.add_patch(p.Rectangle((-half, -half), 2 * half, 2 * half, fill=False, ls="--", ec="0.6"))
        else:
            half = cfg.circle_radius_m
            ax.add_patch(p.Circle((0, 0), half, fill=False, ls="--", ec="0.6"))
        lim = max(half, cfg.circle_radius_m) + 1.0
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        colours = human_colours(cfg.n_humans)
        self._humans = [p.Circle((0, 0), 0.3, fc=c, ec="k", lw=0.8, alpha=0.9) for c in colours]
        for circle in self._humans:
            ax.add_patch(circle)
        self._human_goals = ax.scatter(np.zeros(cfg.n_humans), np.zeros(cfg.n_humans), c=colours, marker="x", s=20)
        (self._goal,) = ax.plot([], [], marker="*", ms=16, color=GOAL_COLOUR, ls="none", label="goal")
        self._robot = p.Circle((0, 0), 0.3, fc=ROBOT_COLOUR, ec="k", lw=1.2, zorder=3)
        ax.add_patch(self._robot)
        (self._heading,) = ax.plot([], [], color="k", lw=1.2, zorder=4)
        self._time = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=11)
        from matplotlib.collections import LineCollection

        self._lim = lim
        self._walls = LineCollection([], colors="#444444", linewidths=2.5, zorder=2.5)
        ax.add_collection(self._walls)

    def draw(self, state: CrowdState, slot: int = 0) -> np.ndarray | None:
        """Update the artists to ``state[slot]``; an (H, W, 3) uint8 frame in rgb_array mode, else None."""
        rp, r = state.robot_pos[slot], float(state.robot_radius[slot])
        self._robot.center, self._robot.radius = tuple(rp), r
        th = float(state.robot_theta[slot])
        self._heading.set_data([rp[0], rp[0] + r * np.cos(th)], [rp[1], rp[1] + r * np.sin(th)])
        self._goal.set_data([state.robot_goal[slot, 0]], [state.robot_goal[slot, 1]])
        for circle, pos, rad in zip(self._humans, state.human_pos[slot], state.human_radius[slot], strict=True):
            circle.center, circle.radius = tuple(pos), float(rad)
        self._human_goals.set_offsets(state.human_goal[slot])
        self._time.set_text(f"t = {float(state.time_s[slot]):.2f} s")
        segs = state.slot_segments(slot)
        self._walls.set_segments(list(segs))  # one (2, 2) array per wall
        lim = max(self._lim, float(np.abs(segs).max()) + 0.5 if len(segs) else 0.0)  # keep the walls in view
        self.ax.set_xlim(-lim, lim)
        self.ax.set_ylim(-lim, lim)
        if self.mode == "human":
            self.fig.canvas.draw_idle()
            self._plt.pause(1.0 / self.fps)
            return None
        assert self._agg is not None  # not human mode: the Agg canvas
        self._agg.draw()
        return np.asarray(self._agg.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        if self.mode == "human":
            self._plt.close(self.fig)
