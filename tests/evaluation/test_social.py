"""The suite's metrics on hand-built trajectories with known answers."""

import math

import numpy as np
import pytest

from crowdplan.evaluation.metrics import wilson_interval
from crowdplan.evaluation.social import (
    cell_summary,
    hit_obstacle,
    intrusion_count,
    intrusion_share,
    mean_ci95,
    min_separation,
    path_irregularity,
    t_quantile_975,
)
from crowdplan.rollout import Case, EpisodeRecord
from crowdplan.types import Outcome


def record(positions, velocities, min_sep, outcome=Outcome.SUCCESS, goal=(4.0, 0.0), segments=None):
    """An episode whose robot visits ``positions`` (T+1) with ``velocities`` (T), goal ``goal``."""
    pos = np.asarray(positions, dtype=float)
    steps = len(pos) - 1
    robot = np.zeros((steps + 1, 9))
    robot[:, :2] = pos
    robot[:, 4], robot[:, 5:7], robot[:, 7] = 0.3, goal, 1.0
    return EpisodeRecord(
        case=Case("test", 0),
        robot=robot,
        humans=np.zeros((steps + 1, 1, 5)),
        human_goals=np.zeros((1, 2)),
        velocities=np.asarray(velocities, dtype=float).reshape(steps, 2),
        action_index=np.full(steps, -1),
        rewards=np.zeros(steps),
        reward_terms={},
        min_separation_m=np.asarray(min_sep, dtype=float),
        outcome=outcome,
        time_s=steps * 0.25,
        time_step_s=0.25,
        obstacle_segments=np.zeros((0, 2, 2)) if segments is None else np.asarray(segments, dtype=float),
    )


def straight(steps=4, min_sep=None, outcome=Outcome.SUCCESS):
    pos = [(0.25 * k, 0.0) for k in range(steps + 1)]
    return record(pos, [(1.0, 0.0)] * steps, [1.0] * steps if min_sep is None else min_sep, outcome)


def test_path_irregularity_is_zero_straight_at_the_goal():
    assert path_irregularity(straight()) == 0.0


def test_path_irregularity_averages_the_angle_to_the_goal_over_moving_steps():
    # At the goal's bearing, then sideways (pi/2), then standing (left out): mean pi/4.
    rec = record([(0.0, 0.0), (0.25, 0.0), (0.25, 0.25), (0.25, 0.25)], [(1.0, 0.0), (0.0, 1.0), (0.0, 0.0)], [1.0] * 3)
    assert path_irregularity(rec) == pytest.approx(math.pi / 4)
    backwards = record([(0.0, 0.0), (-0.25, 0.0)], [(-1.0, 0.0)], [1.0])
    assert path_irregularity(backwards) == pytest.approx(math.pi)
    assert math.isnan(path_irregularity(record([(0.0, 0.0), (0.0, 0.0)], [(0.0, 0.0)], [1.0])))


def test_intrusions_count_steps_and_entries_into_personal_space():
    rec = straight(7, [0.5, 0.1, 0.15, 0.3, 0.05, 0.05, 0.4])
    assert intrusion_share(rec, 0.2) == pytest.approx(4 / 7)
    assert intrusion_count(rec, 0.2) == 2  # two runs of intruding steps
    assert min_separation(rec) == 0.05
    assert intrusion_count(straight(2, [0.1, 0.3]), 0.2) == 1  # inside from the first step
    assert intrusion_count(straight(2, [0.3, 0.3]), 0.2) == 0


def test_a_wall_crossing_is_an_obstacle_collision_and_a_human_collision_is_not():
    wall = [[[0.5, -1.0], [0.5, 1.0]]]
    into_wall = record(
        [(0.0, 0.0), (0.25, 0.0), (0.5, 0.0)], [(1.0, 0.0)] * 2, [1.0, 1.0], Outcome.COLLISION, segments=wall
    )
    assert hit_obstacle(into_wall)
    far_wall = [[[3.5, -1.0], [3.5, 1.0]]]
    into_human = record(
        [(0.0, 0.0), (0.25, 0.0), (0.5, 0.0)], [(1.0, 0.0)] * 2, [1.0, -0.1], Outcome.COLLISION, segments=far_wall
    )
    assert not hit_obstacle(into_human)


def test_t_quantiles_and_the_mean_interval_match_the_tables():
    for df, table in [(1, 12.7062), (4, 2.7764), (10, 2.2281), (30, 2.0423), (100, 1.9840)]:
        assert t_quantile_975(df) == pytest.approx(table, abs=1e-4)
    mean, (lo, hi) = mean_ci95([1.0, 2.0, 3.0, 4.0, 5.0])
    half = 2.7764 * math.sqrt(2.5) / math.sqrt(5)  # sample sd sqrt(2.5)
    assert mean == 3.0 and lo == pytest.approx(3 - half) and hi == pytest.approx(3 + half)
    assert mean_ci95([7.0]) == (7.0, [7.0, 7.0])
    assert math.isnan(mean_ci95([])[0])


def test_cell_summary_of_three_episodes():
    recs = [
        straight(4, [1.0, 1.0, 0.1, 1.0]),  # success in 1.0 s, one intrusion
        straight(8),  # success in 2.0 s
        straight(2, [0.5, -0.1], Outcome.COLLISION),
    ]
    s = cell_summary(recs, 0.2)
    assert s["episodes"] == 3
    assert s["success_rate"] == pytest.approx(2 / 3) and s["success_ci95"] == list(wilson_interval(2, 3))
    assert s["collision_rate"] == pytest.approx(1 / 3) and s["timeout_rate"] == 0.0
    assert s["obstacle_collision_rate"] == 0.0
    assert s["nav_time_s"] == 1.5
    assert s["nav_time_ci95"][0] == pytest.approx(1.5 - 12.7062 * math.sqrt(0.5) / math.sqrt(2))
    assert s["min_separation_m"] == pytest.approx((0.1 + 1.0 - 0.1) / 3)
    assert s["intrusion_share"] == pytest.approx((1 / 4 + 0 + 1 / 2) / 3)
    assert s["intrusions_per_episode"] == pytest.approx(2 / 3)
    assert s["path_irregularity_rad"] == 0.0
