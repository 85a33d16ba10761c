"""Scenario invariants over many seeds: no overlap, antipodal goals, the fixed test start, the radius option."""

import dataclasses

import numpy as np
import pytest

from crowdplan.config import SimConfig
from crowdplan.scenarios import PHASES, ScenarioError, case_rng, sample_episode

SEEDS = range(200)
CIRCLE = SimConfig()
SQUARE = SimConfig(scenario="square_crossing")


def all_agents(spec):
    """Starts, goals and radii of the robot (first) and the humans."""
    starts = np.vstack([spec.robot_pos[None], spec.human_pos])
    goals = np.vstack([spec.robot_goal[None], spec.human_goal])
    radii = np.concatenate([[spec.robot_radius_m], spec.human_radius_m])
    return starts, goals, radii


def min_pair_slack(points, radii, discomfort_m):
    """Smallest centre distance minus (r_i + r_j + discomfort) over all pairs (the rule in scenarios/base.py)."""
    i, j = np.triu_indices(len(points), k=1)
    return (np.linalg.norm(points[i] - points[j], axis=1) - radii[i] - radii[j] - discomfort_m).min()


@pytest.mark.parametrize("phase", ["train", "test"])
@pytest.mark.parametrize(
    "cfg",
    [CIRCLE, SQUARE, SimConfig(randomize_human_radius=True), SimConfig(n_humans=10)],
    ids=["circle", "square", "random_radius", "ten_humans"],
)
def test_nobody_overlaps_at_the_start_or_the_goal(cfg, phase):
    for seed in SEEDS:
        spec = sample_episode(case_rng(phase, seed), cfg, phase)
        starts, goals, radii = all_agents(spec)
        assert min_pair_slack(starts, radii, cfg.discomfort_dist_m) >= 0.0
        assert min_pair_slack(goals, radii, cfg.discomfort_dist_m) >= 0.0


@pytest.mark.parametrize("phase", ["train", "test"])
def test_circle_humans_start_near_the_circle_and_head_for_the_antipodal_point(phase):
    noise = CIRCLE.position_noise_m
    for seed in SEEDS:
        spec = sample_episode(case_rng(phase, seed), CIRCLE, phase)
        assert spec.human_pos.shape == (5, 2)
        np.testing.assert_array_equal(spec.human_goal, -spec.human_pos)
        off_circle = np.abs(np.linalg.norm(spec.human_pos, axis=1) - CIRCLE.circle_radius_m)
        assert off_circle.max() <= noise * np.sqrt(2) + 1e-12
        np.testing.assert_array_equal(spec.human_radius_m, 0.3)
        np.testing.assert_array_equal(spec.human_v_pref, 1.0)


@pytest.mark.parametrize("phase", ["test", "val"])
def test_test_and_validation_robot_goes_from_minus_4_0_to_4_0(phase):
    for seed in range(50):
        spec = sample_episode(case_rng(phase, seed), CIRCLE, phase)
        np.testing.assert_array_equal(spec.robot_pos, [-4.0, 0.0])
        np.testing.assert_array_equal(spec.robot_goal, [4.0, 0.0])
        assert spec.robot_theta == 0.0 and spec.robot_radius_m == 0.3 and spec.robot_v_pref == 1.0


def test_training_robot_starts_on_the_circle_with_the_antipodal_goal():
    angles = []
    for seed in SEEDS:
        spec = sample_episode(case_rng("train", seed), CIRCLE, "train")
        assert np.linalg.norm(spec.robot_pos) == pytest.approx(4.0, abs=1e-12)
        np.testing.assert_array_equal(spec.robot_goal, -spec.robot_pos)
        heading = spec.robot_goal - spec.robot_pos
        assert spec.robot_theta == pytest.approx(np.arctan2(heading[1], heading[0]))
        angles.append(np.arctan2(spec.robot_pos[1], spec.robot_pos[0]))
    # Starts spread around the whole circle (each quadrant holds some of them).
    assert np.histogram(angles, bins=4, range=(-np.pi, np.pi))[0].min() > 20


def test_randomized_radius_is_one_draw_in_0_3_to_0_5_shared_by_all_humans():
    cfg = SimConfig(randomize_human_radius=True)
    radii = []
    for seed in SEEDS:
        spec = sample_episode(case_rng("train", seed), cfg, "train")
        assert np.all(spec.human_radius_m == spec.human_radius_m[0])
        radii.append(spec.human_radius_m[0])
        assert spec.robot_radius_m == 0.3
    radii = np.array(radii)
    assert radii.min() >= 0.3 and radii.max() <= 0.5
    assert radii.max() - radii.min() > 0.15  # really drawn, not fixed


def test_square_crossing_humans_cross_from_one_half_to_the_other():
    half = SQUARE.square_width_m / 2
    sides = []
    for seed in SEEDS:
        spec = sample_episode(case_rng("train", seed), SQUARE, "train")
        assert np.all(spec.human_pos[:, 0] * spec.human_goal[:, 0] <= 0.0)  # opposite halves in x
        assert np.all(np.abs(spec.human_pos) <= half) and np.all(np.abs(spec.human_goal) <= half)
        sides.extend(np.sign(spec.human_pos[:, 0]))
    assert 0.4 < np.mean(np.array(sides) > 0) < 0.6  # both halves used


def test_zero_humans_works():
    for scenario in ("circle_crossing", "square_crossing"):
        spec = sample_episode(case_rng("train", 0), SimConfig(scenario=scenario, n_humans=0), "train")
        assert spec.n_humans == 0 and spec.human_pos.shape == (0, 2) and spec.human_goal.shape == (0, 2)
        assert spec.human_radius_m.shape == (0,)


def test_impossible_crowd_raises_a_one_line_scenario_error():
    with pytest.raises(ScenarioError) as err:
        sample_episode(case_rng("test", 0), SimConfig(n_humans=50), "test")
    message = str(err.value)
    assert "\n" not in message
    assert "cannot place 50 humans" in message and "sim.circle_radius_m" in message


def test_50_humans_fit_on_a_larger_circle():
    cfg = SimConfig(n_humans=50, circle_radius_m=12.0)
    for seed in range(3):
        spec = sample_episode(case_rng("train", seed), cfg, "train")
        starts, goals, radii = all_agents(spec)
        assert spec.n_humans == 50
        assert min_pair_slack(starts, radii, cfg.discomfort_dist_m) >= 0.0
        assert min_pair_slack(goals, radii, cfg.discomfort_dist_m) >= 0.0


def test_cases_are_indexed_and_phases_disjoint():
    a = sample_episode(case_rng("test", 17), CIRCLE, "test")
    b = sample_episode(case_rng("test", 17), CIRCLE, "test")
    np.testing.assert_array_equal(a.human_pos, b.human_pos)
    others = [sample_episode(case_rng(p, 17), CIRCLE, "test") for p in ("val", "train")]
    others.append(sample_episode(case_rng("test", 18), CIRCLE, "test"))
    others.append(sample_episode(case_rng("test", 17, seed=1), CIRCLE, "test"))
    for other in others:
        assert not np.array_equal(a.human_pos, other.human_pos)
    assert set(PHASES) == {"train", "val", "test"}
    with pytest.raises(ValueError, match="unknown phase"):
        case_rng("training", 0)


def test_sampling_does_not_depend_on_unrelated_settings():
    base = sample_episode(case_rng("test", 3), CIRCLE, "test")
    other = sample_episode(case_rng("test", 3), dataclasses.replace(CIRCLE, robot_visible=False), "test")
    np.testing.assert_array_equal(base.human_pos, other.human_pos)
