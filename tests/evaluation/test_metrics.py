"""Metric functions on known values and on synthetic episode records."""

import math

import numpy as np
import pytest

from crowdplan.config import RewardConfig
from crowdplan.evaluation.metrics import discounted_return, episode_row, path_length, summarize, wilson_interval
from crowdplan.rollout import Case, EpisodeRecord
from crowdplan.types import Outcome


@pytest.mark.parametrize(
    ("successes", "n", "expected"),
    [
        (8, 10, (0.4902, 0.9433)),  # textbook Wilson 95% values
        (0, 10, (0.0, 0.2775)),
        (10, 10, (0.7225, 1.0)),
        (99, 100, (0.9455, 0.9982)),
        (50, 100, (0.4038, 0.5962)),
        (0, 0, (0.0, 1.0)),
    ],
)
def test_wilson_interval_known_values(successes, n, expected):
    lo, hi = wilson_interval(successes, n)
    assert lo == pytest.approx(expected[0], abs=5e-5) and hi == pytest.approx(expected[1], abs=5e-5)


def test_wilson_interval_narrows_with_more_episodes():
    lo1, hi1 = wilson_interval(49, 50)
    lo2, hi2 = wilson_interval(490, 500)
    assert hi2 - lo2 < hi1 - lo1 and lo1 < 0.98 < hi1 and lo2 < 0.98 < hi2


def record(index, outcome, steps, rewards, min_sep, speed=1.0):
    """A straight run along x at ``speed`` for ``steps`` steps of 0.25 s."""
    t = np.arange(steps + 1) * 0.25
    robot = np.zeros((steps + 1, 9))
    robot[:, 0] = -4.0 + speed * t
    robot[:, 2] = speed
    robot[:, 4], robot[:, 5], robot[:, 7] = 0.3, 4.0, 1.0
    return EpisodeRecord(
        case=Case("test", index),
        robot=robot,
        humans=np.zeros((steps + 1, 1, 5)),
        human_goals=np.zeros((1, 2)),
        velocities=np.tile([speed, 0.0], (steps, 1)),
        action_index=np.full(steps, -1),
        rewards=np.asarray(rewards, dtype=float),
        reward_terms={
            "collision": np.zeros(steps),
            "success": np.zeros(steps),
            "discomfort": np.zeros(steps),
            "timeout": np.zeros(steps),
        },
        min_separation_m=np.asarray(min_sep, dtype=float),
        outcome=outcome,
        time_s=steps * 0.25,
        time_step_s=0.25,
    )


@pytest.fixture
def records():
    return [
        record(0, Outcome.SUCCESS, 4, [0, 0, 0, 1.0], [0.5, 0.4, 0.3, 0.6]),
        record(1, Outcome.SUCCESS, 8, [0, 0, 0, 0, 0, 0, 0, 1.0], [0.5, 0.1, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5], speed=0.5),
        record(2, Outcome.COLLISION, 2, [-0.05, -0.25], [0.1, -0.01]),
        record(3, Outcome.TIMEOUT, 6, [0] * 6, [1.0] * 6, speed=0.0),
    ]


def test_per_episode_quantities(records):
    g = 0.9**0.25
    assert discounted_return(records[0], RewardConfig()) == pytest.approx(g**3)
    assert discounted_return(records[2], RewardConfig()) == pytest.approx(-0.05 - 0.25 * g)
    assert path_length(records[0]) == pytest.approx(1.0) and path_length(records[3]) == 0.0
    row = episode_row(records[2], RewardConfig(), 0.2)
    assert row == {
        "phase": "test",
        "case": 2,
        "outcome": "collision",
        "time_s": 0.5,
        "steps": 2,
        "return": pytest.approx(-0.05 - 0.25 * g),
        "min_separation_m": -0.01,
        "discomfort_steps": 2,
        "path_length_m": pytest.approx(0.5),
    }


def test_summarize_synthetic_records(records):
    s = summarize(records, RewardConfig(), 0.2)
    g = 0.9**0.25
    assert s["episodes"] == 4
    assert s["success_rate"] == 0.5 and s["collision_rate"] == 0.25 and s["timeout_rate"] == 0.25
    assert s["success_ci95"] == pytest.approx(list(wilson_interval(2, 4)))
    assert s["nav_time_s"] == pytest.approx((1.0 + 2.0) / 2)  # successful episodes only
    assert s["discomfort_frequency"] == pytest.approx(3 / 20)  # steps below 0.2 m over all steps
    assert s["mean_min_separation_m"] == pytest.approx((0.3 + 0.1 - 0.01 + 1.0) / 4)
    assert s["mean_return"] == pytest.approx((g**3 + g**7 + (-0.05 - 0.25 * g) + 0.0) / 4)
    assert s["path_length_m"] == pytest.approx((1.0 + 1.0) / 2)


def test_summarize_without_successes_gives_nan_times(records):
    s = summarize(records[2:], RewardConfig(), 0.2)
    assert s["success_rate"] == 0.0 and math.isnan(s["nav_time_s"]) and math.isnan(s["path_length_m"])
