import numpy as np

from crowdplan import types as T
from crowdplan.config import load_config
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.base import Observation
from crowdplan.policies.dvl import DVLPolicy, lookahead
from crowdplan.policies.features import value_input_dim
from crowdplan.policies.mlp import MLP


def _obs(robot_xy, goal_xy, human_xy, human_v):
    robot = np.zeros((1, T.ROBOT_DIM))
    robot[0, [T.R_PX, T.R_PY, T.R_RADIUS, T.R_GX, T.R_GY, T.R_VPREF]] = [*robot_xy, 0.3, *goal_xy, 1.0]
    humans = np.array([[[*human_xy, *human_v, 0.3]]])
    return Observation(robot, humans, 0.25)


def test_lookahead_moves_robot_by_action_and_humans_at_constant_velocity():
    obs = _obs((0.0, 0.0), (4.0, 0.0), (2.0, 0.0), (-1.0, 0.0))
    unit = ActionSet().unit_velocities
    nxt, nxt_h, dmin, reached = lookahead(obs.robot, obs.humans, unit, 0.25)
    east_full = 1 + 0 * 5 + 4  # heading 0, speed 5/5
    np.testing.assert_allclose(nxt[0, east_full, [T.R_PX, T.R_PY]], [0.25, 0.0])
    np.testing.assert_allclose(nxt_h[0, 0, [T.H_PX, T.H_PY]], [1.75, 0.0])
    # closing at 2 m/s for 0.25 s: centre gap 2 - 0.5 = 1.5, surface gap 1.5 - 0.6 = 0.9
    assert abs(dmin[0, east_full] - 0.9) < 1e-12
    assert not reached.any()


def test_greedy_choice_avoids_certain_collision():
    cfg = load_config()
    # A value net that is zero everywhere: the choice is driven by R alone.
    net = MLP(value_input_dim(1), (4,), np.random.default_rng(0))
    for w in net.weights:
        w[:] = 0.0
    for b in net.biases:
        b[:] = 0.0
    cfg1 = load_config(overrides=["sim.n_humans=1"])
    pol = DVLPolicy(net, ActionSet(cfg.actions), cfg1.reward, cfg1.sim)
    obs = _obs((0.0, 0.0), (4.0, 0.0), (0.7, 0.0), (0.0, 0.0))  # human 0.1 m beyond contact, straight ahead
    q = pol.action_values(obs)
    east_full = 1 + 4
    assert q[0, east_full] == -0.25  # that action collides: terminal, not bootstrapped
    assert pol.act(obs).action_index[0] != east_full
    near_goal = _obs((3.8, 0.0), (4.0, 0.0), (0.0, 3.0), (0.0, 0.0))
    assert pol.action_values(near_goal).max() == 1.0  # reaching the goal is worth the success reward


def test_goal_frame_actions_are_laid_out_from_the_goal_direction():
    cfg = load_config(overrides=["sim.n_humans=1"])
    net = MLP(value_input_dim(1), (4,), np.random.default_rng(0))
    pol = DVLPolicy(net, ActionSet(cfg.actions), cfg.reward, cfg.sim, action_frame="goal")
    obs = _obs((1.0, 1.0), (1.0, 5.0), (-3.0, -3.0), (0.0, 0.0))  # goal straight "north"
    full_heading0 = 1 + 0 * 5 + 4
    np.testing.assert_allclose(pol.index_velocity(np.array([full_heading0]), obs.robot), [[0.0, 1.0]], atol=1e-12)
    unit = pol.unit_velocities(obs.robot)
    assert unit.shape == (1, 81, 2)
    np.testing.assert_allclose(unit[0, full_heading0], [0.0, 1.0], atol=1e-12)
    out = pol.act(obs)
    np.testing.assert_allclose(out.velocities, pol.index_velocity(out.action_index, obs.robot))
    assert abs(out.extras["action_frame_rad"][0] - np.pi / 2) < 1e-12


def test_exploration_keeps_the_policy_action_frame():
    from crowdplan.policies.exploration import EpsilonGreedy

    cfg = load_config(overrides=["sim.n_humans=1"])
    net = MLP(value_input_dim(1), (4,), np.random.default_rng(0))
    pol = DVLPolicy(net, ActionSet(cfg.actions), cfg.reward, cfg.sim, action_frame="goal")
    obs = _obs((0.0, 0.0), (-3.0, 3.0), (3.0, -3.0), (0.0, 0.0))
    out = EpsilonGreedy(pol, pol.actions, 1.0).act(obs, np.random.default_rng(4))
    np.testing.assert_allclose(out.velocities, pol.index_velocity(out.action_index, obs.robot))


def test_exploration_marks_the_steps_it_took():
    from crowdplan.policies.exploration import EpsilonGreedy

    cfg = load_config(overrides=["sim.n_humans=1"])
    net = MLP(value_input_dim(1), (4,), np.random.default_rng(0))
    pol = DVLPolicy(net, ActionSet(cfg.actions), cfg.reward, cfg.sim)
    obs = _obs((0.0, 0.0), (4.0, 0.0), (3.0, -3.0), (0.0, 0.0))
    assert EpsilonGreedy(pol, pol.actions, 1.0).act(obs, np.random.default_rng(1)).extras["explored"].all()
    assert not EpsilonGreedy(pol, pol.actions, 0.0).act(obs, np.random.default_rng(1)).extras["explored"].any()


def test_nearest_n_lets_a_fixed_input_model_act_in_a_larger_crowd():
    import pytest

    from crowdplan.errors import CrowdplanError
    from crowdplan.policies.base import nearest_humans

    cfg = load_config(overrides=["sim.n_humans=1"])
    net = MLP(value_input_dim(1), (4,), np.random.default_rng(0))
    pol = DVLPolicy(net, ActionSet(cfg.actions), cfg.reward, cfg.sim)
    robot = _obs((0.0, 0.0), (4.0, 0.0), (0.0, 0.0), (0.0, 0.0)).robot
    humans = np.array([[[3.0, 0.0, 0.0, 0.0, 0.3], [0.6, 0.0, -1.0, 0.0, 0.3], [-2.0, 2.0, 0.0, 0.0, 0.3]]])
    obs = Observation(robot, humans, 0.25)
    with pytest.raises(CrowdplanError, match="--nearest-n"):
        pol.act(obs)
    near = nearest_humans(obs, 1)
    np.testing.assert_array_equal(near.humans, humans[:, 1:2])
    pol.crowd = "nearest"
    q_all = pol.action_values(obs)
    q_near = pol.action_values(near)
    # the value reads the nearest human either way; the reward still sees the far ones (no change here)
    np.testing.assert_allclose(q_all, q_near)


def test_unicycle_candidates_stay_within_the_turn_limit():
    from crowdplan.sim.kinematics import turn_violation

    cfg = load_config(overrides=["sim.n_humans=1", "sim.kinematics=unicycle"])
    net = MLP(value_input_dim(1), (8,), np.random.default_rng(0))
    for frame in ("world", "goal"):  # a unicycle's actions are turns from its heading whatever the frame
        pol = DVLPolicy(net, ActionSet(cfg.actions, cfg.sim), cfg.reward, cfg.sim, action_frame=frame)
        obs = _obs((0.0, 0.0), (4.0, 0.0), (2.0, 1.0), (-1.0, 0.0))
        obs.robot[0, T.R_THETA] = 2.5
        cand = pol.unit_velocities(obs.robot)
        assert cand.shape == (1, 81, 2)
        assert np.all(turn_violation(cand[0], np.full(81, 2.5), cfg.sim.max_turn_rad) == 0.0)
        out = pol.act(obs)
        np.testing.assert_allclose(out.extras["action_frame_rad"], [2.5])
        assert turn_violation(out.velocities, np.array([2.5]), cfg.sim.max_turn_rad)[0] == 0.0


class _SlotSpy:
    """A value 'network' that records its inputs: V = the first human slot's x."""

    input_dim = value_input_dim(2)
    hidden_sizes = ()
    crowd_size_free = False  # the ValueNet protocol's attributes the policy reads
    members = 1

    def __call__(self, x):
        self.seen = x
        return x[..., 6].astype(np.float64)


def _two_equidistant_humans():
    robot = np.zeros((1, T.ROBOT_DIM))
    robot[0, [T.R_PX, T.R_PY, T.R_RADIUS, T.R_GX, T.R_GY, T.R_VPREF]] = [0.0, 0.0, 0.3, 4.0, 0.0, 1.0]
    # Two standing humans at the same distance ahead-left and ahead-right: a step sideways
    # reorders them for that candidate's own nearest-first sort.
    humans = np.array([[[2.0, 1.5, 0.0, 0.0, 0.3], [2.0, -1.5, 0.0, 0.0, 0.3]]])
    return Observation(robot, humans, 0.25)


def test_decision_slot_order_puts_each_human_in_one_slot_for_every_candidate():
    cfg = load_config(overrides=["sim.n_humans=2"])
    obs = _two_equidistant_humans()
    rotated_y = {}
    for order in ("decision", "candidate"):
        spy = _SlotSpy()
        DVLPolicy(spy, ActionSet(cfg.actions), cfg.reward, cfg.sim, slot_order=order).action_values(obs)
        rotated_y[order] = np.sign(spy.seen[0, :, 7])  # side of the first slot's human, per candidate
    assert len(set(rotated_y["decision"])) == 1  # the same human in slot 1 for all 81 candidates
    assert len(set(rotated_y["candidate"])) == 2  # each candidate's own sort swaps them


def test_slot_order_is_validated():
    import pytest

    cfg = load_config()
    with pytest.raises(ValueError, match="slot_order"):
        DVLPolicy(
            MLP(value_input_dim(5), (4,), np.random.default_rng(0)),
            ActionSet(cfg.actions),
            cfg.reward,
            cfg.sim,
            slot_order="random",
        )


def _mirror_obs(obs):
    robot, humans = obs.robot.copy(), obs.humans.copy()
    for i in (T.R_PY, T.R_VY, T.R_GY):
        robot[..., i] *= -1
    robot[..., T.R_THETA] *= -1
    humans[..., [T.H_PY, T.H_VY]] *= -1
    return Observation(robot, humans, obs.time_step_s)


def test_mirror_averaged_values_are_symmetric_under_reflection_of_the_scene():
    from crowdplan.policies.features import mirror_features, value_features

    cfg = load_config(overrides=["sim.n_humans=2"])
    rng = np.random.default_rng(3)
    net = MLP(value_input_dim(2), (16, 16), rng)  # random weights: not symmetric by themselves
    robot = np.zeros((1, T.ROBOT_DIM))
    robot[0, [T.R_PX, T.R_PY, T.R_VX, T.R_VY, T.R_RADIUS, T.R_GX, T.R_VPREF, T.R_THETA]] = [
        -4.0,
        0.0,
        0.6,
        0.3,
        0.3,
        4.0,
        1.0,
        0.46,
    ]
    humans = np.array([[[-1.0, 0.8, 0.2, -0.7, 0.3], [1.5, -1.7, -0.5, 0.4, 0.3]]])
    obs = Observation(robot, humans, 0.25)
    # The sign flips are a reflection of the features: features of the mirrored scene.
    f = value_features(obs.robot, obs.humans)
    m = _mirror_obs(obs)
    np.testing.assert_allclose(mirror_features(f), value_features(m.robot, m.humans), atol=1e-12)
    # Headings k 2pi/16 reflect to -k; speeds stay. Mirror-averaged Q is exactly symmetric; plain Q is not.
    acts = ActionSet(cfg.actions)
    perm = np.array([0] + [1 + ((-h) % 16) * 5 + s for h in range(16) for s in range(5)])
    for mirror, symmetric in ((True, True), (False, False)):
        pol = DVLPolicy(net, acts, cfg.reward, cfg.sim, mirror=mirror)
        q, qm = pol.action_values(obs), pol.action_values(m)
        assert np.allclose(q[0, perm], qm[0], atol=1e-6) is symmetric
