"""Each config key reaches the code that reads it: setting it changes what that code does.

Keys with a behavioural test of their own elsewhere are not repeated here;
tests/config/test_schema_keys.py checks that every key is named by some test.
"""

import numpy as np
import pytest
import torch

from crowdplan import types as T
from crowdplan.config import load_config
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.base import Observation
from crowdplan.scenarios.base import sample_episode

DVL_TINY = ["dvl.il_episodes=4", "dvl.il_epochs=1", "dvl.rl_episodes=2", "dvl.validation_cases=0"]
A2_TINY = ["a2cmp.imitation=false", "a2cmp.rl_episodes=2", "a2cmp.validation_cases=0", "a2cmp.memory_capacity=500"]


# -- sim, orca, actions -----------------------------------------------------------------------
def test_sim_sizes_and_speeds_reach_the_episode_spec():
    over = ["sim.human_radius_m=0.4", "sim.human_v_pref=1.2", "sim.robot_radius_m=0.25", "sim.robot_v_pref=0.8"]
    spec = sample_episode(np.random.default_rng(0), load_config(overrides=over).sim)
    assert np.all(spec.human_radius_m == 0.4) and np.all(spec.human_v_pref == 1.2)
    assert (spec.robot_radius_m, spec.robot_v_pref) == (0.25, 0.8)


def test_sim_position_noise_m_perturbs_the_circle_starts():
    def radii(noise):
        cfg = load_config(overrides=[f"sim.position_noise_m={noise}"]).sim
        return np.hypot(*sample_episode(np.random.default_rng(3), cfg).human_pos.T)

    np.testing.assert_allclose(radii(0.0), 4.0)
    assert np.abs(radii(0.5) - 4.0).max() > 0.01


def test_sim_square_width_m_bounds_square_crossing_starts():
    for width in (4.0, 14.0):
        over = ["sim.scenario=square_crossing", f"sim.square_width_m={width}", "sim.n_humans=3"]
        pos = sample_episode(np.random.default_rng(1), load_config(overrides=over).sim).human_pos
        assert np.abs(pos).max() <= width / 2
    assert np.abs(pos).max() > 2.0  # the wide square uses its width


def test_orca_margins_and_obstacle_horizon_reach_rvo2():
    from crowdplan.sim.orca import add_agents, new_simulator

    cfg = load_config(overrides=["orca.radius_margin_m=0.05", "orca.time_horizon_obst_s=2.5"]).orca
    sim = new_simulator(cfg, 0.25)
    add_agents(sim, cfg, np.zeros((1, 2)), np.zeros((1, 2)), np.array([0.3]), np.array([1.0]))
    assert sim.get_agent_radius(0) == pytest.approx(0.35)
    assert sim.get_agent_time_horizon_obst(0) == pytest.approx(2.5)


def test_orca_robot_safety_space_m_makes_the_orca_robot_keep_further_away():
    from crowdplan.policies.orca import OrcaPolicy

    robot = np.zeros((1, T.ROBOT_DIM))
    robot[0, [T.R_GX, T.R_RADIUS, T.R_VPREF]] = 4.0, 0.3, 1.0
    humans = np.array([[[1.0, 0.05, -0.5, 0.0, 0.3]]])  # almost head-on
    obs = Observation(robot, humans, 0.25)

    def velocity(space):
        return OrcaPolicy(load_config(overrides=[f"orca.robot_safety_space_m={space}"]).orca).act(obs).velocities

    assert not np.allclose(velocity(0.0), velocity(0.5))


def test_actions_speed_spacing_sets_the_speed_fractions():
    linear = ActionSet(load_config().actions).speed_fractions
    exponential = ActionSet(load_config(overrides=["actions.speed_spacing=exponential"]).actions).speed_fractions
    np.testing.assert_allclose(linear, [0.2, 0.4, 0.6, 0.8, 1.0])
    np.testing.assert_allclose(exponential, (np.exp(np.arange(1, 6) / 5) - 1) / (np.e - 1))


# -- dvl --------------------------------------------------------------------------------------
def test_dvl_heading_feature_and_action_frame_shape_the_lookahead(tmp_path):
    from crowdplan.training.dvl import DVLTrainer

    over = [*DVL_TINY, "dvl.heading_feature=false", "dvl.action_frame=goal"]
    trainer = DVLTrainer(load_config(overrides=over), tmp_path / "h", progress=False)
    policy = trainer.policy()
    assert policy.heading is False and policy.action_frame == "goal"
    robot = np.zeros((1, T.ROBOT_DIM))
    robot[0, [T.R_GX, T.R_THETA, T.R_RADIUS, T.R_VPREF]] = 4.0, 1.0, 0.3, 1.0
    humans = np.array([[[2.0, 0.5, 0.0, 0.0, 0.3]] * 5]).reshape(1, 5, 5)
    with_heading = DVLTrainer(load_config(overrides=DVL_TINY), tmp_path / "g", progress=False)
    assert not np.array_equal(trainer._encode(robot, humans), with_heading._encode(robot, humans))
    goal_up = robot.copy()
    goal_up[0, [T.R_GX, T.R_GY]] = 0.0, 4.0  # heading 0 of the goal frame points at the goal
    np.testing.assert_allclose(policy.index_velocity(np.array([5]), goal_up), [[0.0, 1.0]], atol=1e-12)


def test_dvl_learning_rates_momentum_batch_and_demonstrator_reach_the_updates(tmp_path, monkeypatch):
    import crowdplan.training.dvl as dvl
    import crowdplan.training.imitation as imitation

    seen = {}
    original_imitate, original_orca = dvl.imitate_value, imitation.OrcaPolicy

    def imitate(net, data, epochs, lr, momentum, batch_size, rng):
        seen["il"] = (lr, momentum, batch_size)
        return original_imitate(net, data, epochs, lr, momentum, batch_size, rng)

    def orca(cfg):
        seen["safety"] = cfg.robot_safety_space_m
        return original_orca(cfg)

    monkeypatch.setattr(dvl, "imitate_value", imitate)
    monkeypatch.setattr(imitation, "OrcaPolicy", orca)
    over = ["dvl.il_lr=0.02", "dvl.rl_lr=0.003", "dvl.momentum=0.5", "dvl.batch_size=7", "dvl.il_safety_space_m=0.2"]
    trainer = dvl.DVLTrainer(load_config(overrides=[*DVL_TINY, *over, "dvl.ensemble=1"]), tmp_path, progress=False)
    trainer.imitation()
    steps = []
    step = trainer.model.sgd_mse_step
    trainer.model.sgd_mse_step = lambda x, y, lr, m: steps.append((x.shape, lr, m)) or step(x, y, lr, m)
    trainer.optimise(2)
    assert seen == {"il": (0.02, 0.5, 7), "safety": 0.2}
    assert steps == [((7, trainer.model.input_dim), 0.003, 0.5)] * 2


def test_dvl_epsilon_schedule_keys_set_the_exploration_rate(tmp_path):
    from crowdplan.training.dvl import DVLTrainer

    over = [*DVL_TINY, "dvl.epsilon_start=0.8", "dvl.epsilon_end=0.2", "dvl.epsilon_decay_episodes=2"]
    trainer = DVLTrainer(load_config(overrides=over), tmp_path, progress=False)
    rows = []
    for _ in range(3):
        rows.extend(trainer.rl_episodes())
    assert [r["train/epsilon"] for r in rows] == pytest.approx([0.8, 0.5, 0.2])


# -- a2cmp ------------------------------------------------------------------------------------
def _a2cmp(tmp_path, over):
    from crowdplan.training.a2cmp import A2CMPTrainer

    return A2CMPTrainer(load_config(overrides=[*A2_TINY, *over]), tmp_path, progress=False)


def test_a2cmp_hidden_sizes_and_frame_shape_the_networks(tmp_path):
    from crowdplan.policies.features import joint_state

    trainer = _a2cmp(tmp_path, ["a2cmp.hidden_sizes=[16, 8]", "a2cmp.frame=world"])
    assert trainer.learner.hidden_sizes == (16, 8) and trainer.learner.linear2.out_features == 8
    robot = np.zeros((1, T.ROBOT_DIM))
    robot[0, [T.R_PX, T.R_GX, T.R_RADIUS, T.R_VPREF]] = 1.0, 4.0, 0.3, 1.0
    humans = np.zeros((1, 5, 5))
    np.testing.assert_array_equal(trainer._encode(robot, humans), joint_state(robot, humans, "world"))
    assert trainer.policy().frame == "world"


def test_a2cmp_loss_keys_reach_every_update(tmp_path, monkeypatch):
    import crowdplan.training.a2cmp as a2

    calls = []
    original = a2.a2cmp_losses

    def losses(logits, values, actions, targets, entropy, critic, **kw):
        calls.append({"rows": len(actions), "critic": critic, **kw})
        return original(logits, values, actions, targets, entropy, critic, **kw)

    monkeypatch.setattr(a2, "a2cmp_losses", losses)
    over = ["a2cmp.batch_size=6", "a2cmp.minibatches_per_episode=3", "a2cmp.critic_coef=0.7", "a2cmp.ratio_clip=1.5"]
    over.append("a2cmp.act_batch=1")  # one episode per rl_episodes() call, so its 3 minibatches
    trainer = _a2cmp(tmp_path / "r", [*over, "a2cmp.normalize_advantage=false"])
    list(trainer.rl_episodes())
    assert len(calls) == 3 and all(c["rows"] == 6 and c["critic"] == 0.7 for c in calls)
    assert all(c["ratio_clip"] == 1.5 and c["behaviour_probs"] is not None for c in calls)
    assert not any(c["normalize_advantage"] for c in calls)
    calls.clear()
    log = _a2cmp(tmp_path / "l", [*over, "a2cmp.policy_loss=log"])
    list(log.rl_episodes())
    assert calls and all(c["behaviour_probs"] is None and c["normalize_advantage"] for c in calls)


def test_a2cmp_td_lambda_sets_the_stored_targets(tmp_path, monkeypatch):
    import crowdplan.training.a2cmp as a2

    lambdas = []
    original = a2.lambda_returns
    monkeypatch.setattr(a2, "lambda_returns", lambda *args: lambdas.append(args[-1]) or original(*args))
    trainer = _a2cmp(tmp_path, ["a2cmp.td_lambda=0.3", "a2cmp.rl_episodes=4", "a2cmp.act_batch=1"])
    while not lambdas and trainer.episode < 4:  # the first qualified episode is stored
        list(trainer.rl_episodes())
    assert lambdas and set(lambdas) == {0.3}


def test_a2cmp_act_batch_acts_the_same_cases_side_by_side_up_to_each_sync_and_checkpoint(tmp_path):
    over = ["a2cmp.act_batch=4", "a2cmp.sync_every_episodes=6", "a2cmp.checkpoint_every=5", "a2cmp.rl_episodes=12"]
    trainer = _a2cmp(tmp_path / "a", over)
    lengths = []
    while trainer.episode < 12:
        lengths.append(trainer.batch_length(4, 6))
        trainer.episode += lengths[-1]
    assert lengths == [4, 1, 1, 4, 2]  # ends at 4 (size), 5 (checkpoint), 6 (sync), 10 (checkpoint), 12 (the end)
    trainer.episode = 0
    side_by_side = trainer.act(3)
    one_by_one = _a2cmp(tmp_path / "b", over)
    for i, rec in enumerate(side_by_side):
        one_by_one.episode = i
        (alone,) = one_by_one.act(1)
        assert rec.case == alone.case
        np.testing.assert_array_equal(rec.humans[0], alone.humans[0])  # the same crowd
        np.testing.assert_array_equal(rec.robot[0], alone.robot[0])


def test_a2cmp_sync_every_episodes_refreshes_the_behaviour_network(tmp_path):
    trainer = _a2cmp(tmp_path, ["a2cmp.sync_every_episodes=3"])
    with torch.no_grad():
        for p in trainer.learner.parameters():
            p.add_(1.0)

    def same():
        pairs = zip(trainer.learner.parameters(), trainer.behaviour.parameters(), strict=True)
        return all(torch.equal(a, b) for a, b in pairs)

    trainer.episode = 2
    trainer.sync()
    assert not same()
    trainer.episode = 3
    trainer.sync()
    assert same()


def test_a2cmp_imitation_keys_reach_the_imitation(tmp_path, monkeypatch):
    import crowdplan.training.a2cmp as a2
    from crowdplan.policies.straight import StraightLinePolicy

    seen = {}
    original = a2.imitate_actor_critic

    def imitate(net, data, epochs, lr, batch_size, critic_coef, rng, regret_coef=0.0):
        seen.update(lr=lr, batch=batch_size, critic=critic_coef)
        return original(net, data, epochs, lr, batch_size, critic_coef, rng, regret_coef=regret_coef)

    monkeypatch.setattr(a2, "imitate_actor_critic", imitate)
    over = ["a2cmp.il_episodes=2", "a2cmp.il_epochs=1", "a2cmp.il_regret_coef=0", "a2cmp.il_lr=0.05"]
    cfg = load_config(overrides=[*A2_TINY, "a2cmp.imitation=true", *over, "a2cmp.batch_size=9"])
    a2.A2CMPTrainer(cfg, tmp_path, teacher=StraightLinePolicy(), progress=False).imitation()
    assert seen == {"lr": 0.05, "batch": 9, "critic": 0.5}


# -- eval -------------------------------------------------------------------------------------
def test_eval_episodes_and_phase_are_the_evaluation_defaults():
    from crowdplan.evaluation.runner import evaluate
    from crowdplan.policies.straight import StraightLinePolicy

    cfg = load_config(overrides=["eval.episodes=2", "eval.phase=val", "sim.n_humans=1"])
    summary = evaluate(cfg, StraightLinePolicy()).summary
    assert (summary["episodes"], summary["phase"]) == (2, "val")
