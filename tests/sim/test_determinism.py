"""Determinism: a case is the same episode every time, alone or in a batch of any size.

B = 1 runs the world's one-slot fast path and B > 1 the batched path, so these
tests also hold the two implementations of a step to bit-identical results.
"""

import numpy as np
import pytest

from crowdplan.config import load_config
from crowdplan.policies.base import PolicyOutput
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.rollout import EpisodeRecord, cases_for, run_episodes
from crowdplan.types import R_GX, R_GY, R_PX, R_PY, R_VPREF, Outcome


class Heading:
    """A deterministic robot that heads for its goal at 0.8 v_pref, bent by a fixed angle (so it meets humans)."""

    name = "heading"

    def act(self, obs, rng):
        delta = obs.robot[:, [R_GX, R_GY]] - obs.robot[:, [R_PX, R_PY]]
        angle = np.arctan2(delta[:, 1], delta[:, 0]) + 0.3
        speed = 0.8 * obs.robot[:, R_VPREF]
        vel = np.stack([np.cos(angle), np.sin(angle)], axis=1) * speed[:, None]
        return PolicyOutput(vel, np.full(len(vel), -1))


def assert_same_records(a: list[EpisodeRecord], b: list[EpisodeRecord]) -> None:
    assert len(a) == len(b)
    for ra, rb in zip(a, b, strict=True):
        assert ra.case == rb.case and ra.outcome == rb.outcome and ra.time_s == rb.time_s
        for name in ("robot", "humans", "human_goals", "velocities", "action_index", "rewards", "min_separation_m"):
            x, y = getattr(ra, name), getattr(rb, name)
            assert x.shape == y.shape and x.dtype == y.dtype, name
            assert x.tobytes() == y.tobytes(), f"{name} differs in case {ra.case}"
        for term in ra.reward_terms:
            assert ra.reward_terms[term].tobytes() == rb.reward_terms[term].tobytes()


SETTINGS = {
    "visible": [],
    "invisible": ["sim.robot_visible=false"],
    "random_radius": ["sim.randomize_human_radius=true"],
    "square": ["sim.scenario=square_crossing"],
    "constant_velocity": ["sim.human_policy=constant_velocity"],
    "no_humans": ["sim.n_humans=0"],
    "ten_humans": ["sim.n_humans=10", "sim.circle_radius_m=5"],
}


@pytest.mark.parametrize("setting", sorted(SETTINGS))
@pytest.mark.parametrize("policy", [OrcaPolicy(), Heading()], ids=["orca", "heading"])
def test_batch_of_8_gives_exactly_the_records_of_single_runs(setting, policy):
    cfg = load_config(None, SETTINGS[setting])
    cases = cases_for("train", 12)  # more cases than slots: slots are reused mid-run
    single = run_episodes(cfg, policy, cases, np.random.default_rng(0), batch_size=1)
    batched = run_episodes(cfg, policy, cases, np.random.default_rng(0), batch_size=8)
    assert_same_records(single, batched)
    if setting == "visible":
        outcomes = {r.outcome for r in single}
        assert Outcome.SUCCESS in outcomes  # the comparison covers finished and reused slots


def test_same_case_gives_the_identical_episode_every_time():
    cfg = load_config()
    cases = cases_for("test", 4)
    first = run_episodes(cfg, OrcaPolicy(cfg.orca), cases, np.random.default_rng(0))
    again = run_episodes(cfg, OrcaPolicy(cfg.orca), list(reversed(cases)), np.random.default_rng(1), batch_size=3)
    assert_same_records(first, list(reversed(again)))
    assert not np.array_equal(first[0].humans[0], first[1].humans[0])  # different cases differ


def test_records_are_complete_and_consistent():
    cfg = load_config()
    (rec,) = run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 1), np.random.default_rng(0))
    t = rec.steps
    assert rec.robot.shape == (t + 1, 9) and rec.humans.shape == (t + 1, 5, 5) and rec.velocities.shape == (t, 2)
    assert rec.time_s == pytest.approx(t * 0.25)
    np.testing.assert_allclose(rec.robot[1:, [R_PX, R_PY]], rec.robot[:-1, [R_PX, R_PY]] + rec.velocities * 0.25)
    np.testing.assert_array_equal(rec.robot[0, [R_PX, R_PY]], [-4.0, 0.0])
