"""§IV.B's disc training distribution (``sim.train_positions = "disc"``): invariants and the radius law."""

import numpy as np
import pytest

from crowdplan.config import SimConfig
from crowdplan.config.schema import ConfigValueError
from crowdplan.scenarios import case_rng, sample_episode

DISC = SimConfig(train_positions="disc")
SEEDS = range(300)


def _agents(spec):
    starts = np.vstack([spec.robot_pos[None], spec.human_pos])
    goals = np.vstack([spec.robot_goal[None], spec.human_goal])
    return starts, goals, np.concatenate([[spec.robot_radius_m], spec.human_radius_m])


def _slack(points, radii, discomfort_m):
    i, j = np.triu_indices(len(points), k=1)
    return (np.linalg.norm(points[i] - points[j], axis=1) - radii[i] - radii[j] - discomfort_m).min()


@pytest.mark.parametrize("cfg", [DISC, SimConfig(train_positions="disc", randomize_human_radius=True)])
def test_nobody_overlaps_at_the_start_or_the_goal(cfg):
    for seed in SEEDS:
        starts, goals, radii = _agents(sample_episode(case_rng("train", seed), cfg, "train"))
        assert _slack(starts, radii, cfg.discomfort_dist_m) >= 0.0
        assert _slack(goals, radii, cfg.discomfort_dist_m) >= 0.0


def test_goals_lie_in_the_disc_and_starts_are_their_antipodes():
    for seed in SEEDS:
        spec = sample_episode(case_rng("train", seed), DISC, "train")
        starts, goals, radii = _agents(spec)
        np.testing.assert_array_equal(starts, -goals)
        rho = np.linalg.norm(goals, axis=1)
        assert np.all(rho <= DISC.circle_radius_m + 1e-12)
        # At least one own radius from the centre: nobody starts on (within a radius of) its goal.
        assert np.all(rho >= radii - 1e-12)
        assert np.linalg.norm(spec.robot_goal - spec.robot_pos) >= 2 * spec.robot_radius_m
        heading = spec.robot_goal - spec.robot_pos
        assert spec.robot_theta == pytest.approx(np.arctan2(heading[1], heading[0]))


def test_goal_radius_is_uniform_in_area():
    """P(rho <= x) = (x^2 - a^2) / (R^2 - a^2): a Kolmogorov-Smirnov distance well under the 1% critical value."""
    rho = np.array(
        [np.linalg.norm(sample_episode(case_rng("train", s), DISC, "train").robot_goal) for s in range(2000)]
    )
    a, r = DISC.robot_radius_m, DISC.circle_radius_m
    x = np.sort(rho)
    cdf = (x**2 - a**2) / (r**2 - a**2)
    n = len(x)
    ks = max(np.max(np.arange(1, n + 1) / n - cdf), np.max(cdf - np.arange(n) / n))
    assert ks < 1.63 / np.sqrt(n)
    # Uniform in radius (the other reading) would put half the goals within 2.15 m; area puts about a quarter.
    assert 0.2 < np.mean(rho < (a + r) / 2) < 0.33


@pytest.mark.parametrize("phase", ["test", "val"])
def test_validation_and_test_cases_are_unchanged(phase):
    for seed in range(100):
        a = sample_episode(case_rng(phase, seed), SimConfig(), phase)
        b = sample_episode(case_rng(phase, seed), DISC, phase)
        for field in ("robot_pos", "robot_goal", "human_pos", "human_goal", "human_radius_m"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_circle_stays_the_default_and_disc_changes_training_episodes():
    assert SimConfig().train_positions == "circle"
    a = sample_episode(case_rng("train", 5), SimConfig(), "train")
    b = sample_episode(case_rng("train", 5), DISC, "train")
    assert np.linalg.norm(a.robot_pos) == pytest.approx(4.0)
    assert not np.array_equal(a.robot_pos, b.robot_pos)


def test_unknown_value_and_square_scene_are_rejected_with_the_fix():
    with pytest.raises(ConfigValueError, match="sim.train_positions.*circle, disc"):
        SimConfig(train_positions="ring")
    with pytest.raises(ConfigValueError, match='sim.scenario = "circle_crossing"'):
        SimConfig(train_positions="disc", scenario="square_crossing")


def test_disc_with_a_non_default_world_is_refused_not_ignored():
    from crowdplan.config.world import WorldConfig
    from crowdplan.scenarios import ScenarioError

    with pytest.raises(ScenarioError, match='sim.train_positions = "circle"'):
        sample_episode(case_rng("train", 0), DISC, "train", WorldConfig(scene="random_obstacles"))
