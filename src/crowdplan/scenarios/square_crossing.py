"""Square crossing (CrowdNav): humans start on one side of a square and cross to the other."""

from __future__ import annotations

import numpy as np

from crowdplan.config import SimConfig
from crowdplan.scenarios.base import place_without_overlap


def sample_humans(rng: np.random.Generator, cfg: SimConfig, robot_pos, robot_goal, human_radius):
    """Start in a random half of the square, goal anywhere in the opposite half."""
    w = cfg.square_width_m

    def draw(g: np.random.Generator):
        side = 1.0 if g.random() > 0.5 else -1.0
        start = np.array([side * g.random() * w / 2, (g.random() - 0.5) * w])
        goal = np.array([-side * g.random() * w / 2, (g.random() - 0.5) * w])
        return start, goal

    return place_without_overlap(draw, rng, cfg, robot_pos, robot_goal, human_radius, f"a {w} m square")
