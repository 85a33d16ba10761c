"""A replayed scene's absent pedestrians (radius < 0) are not drawn, and do not stretch the axes."""

import numpy as np

from crowdplan.config import load_config
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.rollout import cases_for, run_episodes
from crowdplan.visualization.common import shown, world_bounds
from crowdplan.visualization.scenario import scenario_figure
from crowdplan.visualization.trajectories import trajectory_figure
from crowdplan.visualization.video import render_frames

SCENE = [
    "sim.n_humans=20",  # more slots than the shipped example's 12 walkers: some are never filled
    "sim.time_limit_s=4.0",
    'world.human_models=["replay"]',
    "world.model_shares=[1]",
    'world.tracks_mode="scene"',
]


def test_absent_pedestrians_are_not_drawn():
    cfg = load_config(overrides=SCENE)
    (rec,) = run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 1), np.random.default_rng(0))
    absent = rec.humans[..., 4] < 0
    assert absent.all(axis=0).any()  # a slot nobody fills, parked far away
    drawn = shown(rec)
    assert np.isnan(drawn.humans[absent][:, :2]).all() and (drawn.humans[~absent] == rec.humans[~absent]).all()
    x0, x1, y0, y1 = world_bounds([rec])
    assert max(abs(x0), abs(x1), abs(y0), abs(y1)) < 50.0  # the parked slots (1 km away) are left out
    for make in (scenario_figure, trajectory_figure):
        make(rec)
    assert next(iter(render_frames(rec, size_in=3.0, dpi=60, max_frames=1))).size
