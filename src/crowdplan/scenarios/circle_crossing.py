"""Circle crossing (paper Figs. 1 and 3): humans start on a circle and head for the antipodal point."""

from __future__ import annotations

import numpy as np

from crowdplan.config import SimConfig
from crowdplan.scenarios.base import disc_point, place_without_overlap


def sample_humans(rng: np.random.Generator, cfg: SimConfig, robot_pos, robot_goal, human_radius):
    """Starts at a random angle on the circle plus U(-noise, noise) per axis; goal = -start."""
    r, noise = cfg.circle_radius_m, cfg.position_noise_m

    def draw(g: np.random.Generator):
        angle = g.uniform(0.0, 2.0 * np.pi)
        start = np.array([r * np.cos(angle), r * np.sin(angle)]) + g.uniform(-noise, noise, size=2)
        return start, -start

    return place_without_overlap(draw, rng, cfg, robot_pos, robot_goal, human_radius, f"a {r} m circle")


def sample_humans_in_disc(rng: np.random.Generator, cfg: SimConfig, robot_pos, robot_goal, human_radius):
    """§IV.B read literally: each goal anywhere in the disc (uniform in area), start = -goal.

    Goals keep at least the human's radius from the centre, so no human starts on its goal.
    """
    r, inner = cfg.circle_radius_m, float(np.max(human_radius, initial=0.0))

    def draw(g: np.random.Generator):
        goal = disc_point(g, r, inner)
        return -goal, goal

    return place_without_overlap(draw, rng, cfg, robot_pos, robot_goal, human_radius, f"a {r} m disc")
