"""The ORCA robot policy: goal seeking, avoidance, safety space, speed limit and batching."""

import numpy as np

from crowdplan.config import OrcaConfig, load_config
from crowdplan.evaluation.metrics import summarize
from crowdplan.policies import Observation, Policy
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.rollout import cases_for, run_episodes
from crowdplan.types import Outcome


def observation(robot_pos, goal, humans=(), robot_vel=(0.0, 0.0), v_pref=1.0):
    robot = np.array([[*robot_pos, *robot_vel, 0.3, *goal, v_pref, 0.0]])
    hum = np.asarray(humans, dtype=float).reshape(1, -1, 5)
    return Observation(robot, hum, 0.25)


def test_is_a_policy_with_continuous_actions():
    policy = OrcaPolicy()
    assert isinstance(policy, Policy) and policy.name == "orca"
    out = policy.act(observation((0.0, 0.0), (4.0, 0.0)), np.random.default_rng(0))
    np.testing.assert_array_equal(out.action_index, [-1])


def test_alone_it_heads_straight_for_the_goal_at_v_pref_and_slows_in_the_last_metre():
    policy = OrcaPolicy()
    np.testing.assert_allclose(policy.act(observation((0.0, 0.0), (3.0, 4.0))).velocities, [[0.6, 0.8]], atol=1e-6)
    np.testing.assert_allclose(policy.act(observation((0.0, 0.0), (0.0, 0.5))).velocities, [[0.0, 0.5]], atol=1e-6)
    fast = policy.act(observation((0.0, 0.0), (-4.0, 0.0), v_pref=1.5)).velocities
    np.testing.assert_allclose(fast, [[-1.5, 0.0]], atol=1e-6)


def test_it_deviates_for_a_human_in_its_way_and_never_exceeds_v_pref():
    human = [[1.0, 0.02, -1.0, 0.0, 0.3]]  # walking straight at the robot
    vel = OrcaPolicy().act(observation((0.0, 0.0), (4.0, 0.0), human, robot_vel=(1.0, 0.0))).velocities[0]
    assert vel[1] < -0.2  # it sidesteps (the human is slightly to its left) instead of keeping (1, 0)
    assert np.hypot(*vel) <= 1.0 + 1e-12


def test_batched_act_equals_single_acts():
    rng = np.random.default_rng(3)
    robots = np.column_stack(
        [
            rng.uniform(-3, 3, (4, 2)),
            rng.uniform(-0.5, 0.5, (4, 2)),
            np.full(4, 0.3),
            rng.uniform(-3, 3, (4, 2)),
            np.ones(4),
            np.zeros(4),
        ]
    )
    humans = np.concatenate(
        [rng.uniform(-3, 3, (4, 3, 2)), rng.uniform(-0.7, 0.7, (4, 3, 2)), np.full((4, 3, 1), 0.3)], axis=2
    )
    policy = OrcaPolicy()
    batch = policy.act(Observation(robots, humans, 0.25)).velocities
    for i in range(4):
        single = policy.act(Observation(robots[i : i + 1], humans[i : i + 1], 0.25)).velocities[0]
        np.testing.assert_array_equal(batch[i], single)
    assert np.all(np.hypot(*batch.T) <= 1.0 + 1e-12)


def test_safety_space_keeps_more_distance():
    cfg = load_config(None, ["sim.human_policy=constant_velocity"])
    cases = cases_for("test", 8)
    tight = run_episodes(cfg, OrcaPolicy(OrcaConfig()), cases, np.random.default_rng(0))
    wide = run_episodes(cfg, OrcaPolicy(OrcaConfig(robot_safety_space_m=0.15)), cases, np.random.default_rng(0))
    tight_sep = np.mean([r.min_separation_m.min() for r in tight])
    wide_sep = np.mean([r.min_separation_m.min() for r in wide])
    assert wide_sep > tight_sep + 0.02


def test_visible_orca_robot_succeeds_on_test_cases():
    cfg = load_config()
    recs = run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 30), np.random.default_rng(0), batch_size=8)
    summary = summarize(recs, cfg.reward, cfg.sim.discomfort_dist_m)
    assert summary["success_rate"] >= 0.9
    assert sum(r.outcome is Outcome.COLLISION for r in recs) <= 2


def test_invisible_robot_is_much_worse_than_visible():
    cfg = load_config(None, ["sim.robot_visible=false"])
    recs = run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 60), np.random.default_rng(0), batch_size=16)
    rate = summarize(recs, cfg.reward, 0.2)["success_rate"]
    assert 0.25 <= rate <= 0.65  # CrowdNav's published figure in this setting is 0.43 (wide band for 60 cases)
