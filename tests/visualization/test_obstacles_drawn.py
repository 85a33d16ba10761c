"""Static obstacles appear in scenario figures, trajectory figures and animation frames."""

import numpy as np
import pytest
from matplotlib.collections import LineCollection

from crowdplan.config import load_config
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.rollout import cases_for, run_episodes
from crowdplan.visualization.scenario import scenario_figure
from crowdplan.visualization.trajectories import trajectory_figure
from crowdplan.visualization.video import render_frames


@pytest.fixture(scope="module")
def room_record():
    cfg = load_config(overrides=["sim.n_humans=2", "sim.time_limit_s=1.0", "world.scene=room"])
    return run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 1), np.random.default_rng(0))[0]


def obstacle_lines(fig):
    return [
        c for ax in fig.axes for c in ax.collections if isinstance(c, LineCollection) and c.get_linewidth()[0] == 2.5
    ]


def test_figures_draw_every_obstacle_edge(room_record):
    for make in (scenario_figure, trajectory_figure):
        fig = make(room_record)
        (lines,) = obstacle_lines(fig)
        assert len(lines.get_segments()) == len(room_record.obstacle_segments) == 4 + 4 * 4 + 4


def test_animation_frames_show_the_walls(room_record):
    frames = render_frames(room_record, size_in=3.0, dpi=60, max_frames=1)
    frame = next(iter(frames))
    assert (frame.reshape(-1, 3) == [0x44, 0x44, 0x44]).all(axis=1).sum() > 100  # the walls' dark grey


def test_open_records_draw_no_obstacles(records):
    assert not obstacle_lines(trajectory_figure(records[0]))
