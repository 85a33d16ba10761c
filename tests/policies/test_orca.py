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


# Outcome and steps of test cases 0-11 from main before the ORCA robot learned walls (issue 17):
# open scenes must keep the original code path, so these stay exactly as they were.
OPEN_VISIBLE = ["S37", "S40", "S42", "S42", "S40", "S40", "S39", "S63", "S42", "S45", "S36", "S38"]
OPEN_INVISIBLE = ["S44", "C24", "S48", "S41", "S39", "C14", "C16", "C40", "S38", "C24", "S47", "S50"]


def test_open_world_episodes_are_unchanged():
    for visible, expected in (("true", OPEN_VISIBLE), ("false", OPEN_INVISIBLE)):
        cfg = load_config(None, [f"sim.robot_visible={visible}"])
        recs = run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 12), np.random.default_rng(0), batch_size=4)
        assert [r.outcome.name[0] + str(r.steps) for r in recs] == expected


def wall_hits(records) -> int:
    """Episodes in which the robot's swept path touches an obstacle edge."""
    from crowdplan.sim.obstacles import sweep_distance

    hits = 0
    for r in records:
        p = r.robot[:, :2]
        gap = sweep_distance(p[:-1], p[1:], r.obstacle_segments).min() - r.robot[0, 4]
        hits += bool(gap <= 0.0)
    return hits


class MapBlind(OrcaPolicy):
    """The ORCA robot as it was before it read the map."""

    def act(self, obs, rng=None):
        return super().act(Observation(obs.robot, obs.humans, obs.time_step_s, obs.max_turn_rad), rng)


def test_the_orca_robot_keeps_off_the_walls_of_obstacle_scenes():
    for scene in ("corridor", "room"):
        cfg = load_config(None, ["sim.n_humans=3", f"world.scene={scene}"])
        cases = cases_for("test", 6)
        recs = run_episodes(cfg, OrcaPolicy(cfg.orca), cases, np.random.default_rng(0), batch_size=3)
        assert wall_hits(recs) == 0, scene
        assert sum(r.outcome is Outcome.SUCCESS for r in recs) >= 4, scene
    # Without the map it drives into the room's table on its straight line.
    blind = run_episodes(cfg, MapBlind(cfg.orca), cases, np.random.default_rng(0), batch_size=3)
    assert wall_hits(blind) >= 5


def test_it_routes_round_a_wall_in_its_way_and_rvo2_keeps_it_off():
    wall = (np.array([[1.0, -1.0], [1.0, 1.0]]),)  # a thin wall across the straight line to the goal
    obs = observation((0.0, 0.0), (3.0, 0.0))
    obs = Observation(obs.robot, obs.humans, 0.25, None, None, (wall,))
    vel = OrcaPolicy().act(obs).velocities[0]
    assert abs(vel[1]) > 0.3 and np.hypot(*vel) <= 1.0 + 1e-12  # heads for a corner of the wall
    # RVO2's obstacle constraint: 0.4 m in front of the wall it does not drive on into it.
    close = observation((0.55, 0.0), (3.0, 0.0), robot_vel=(1.0, 0.0))
    close = Observation(close.robot, close.humans, 0.25, None, None, (wall,))
    ahead = OrcaPolicy().act(close).velocities[0]
    assert 0.55 + ahead[0] * 0.25 < 1.0 - 0.3
