"""Tiny end-to-end runs of both trainers: they learn nothing, but every phase, the files and resume are exercised."""

import json

import numpy as np
import pytest
import torch

from crowdplan import types as T
from crowdplan.config import load_config
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.base import PolicyOutput
from crowdplan.policies.loading import load_policy
from crowdplan.training.a2cmp import A2CMPTrainer
from crowdplan.training.dvl import DVLTrainer, epsilon_at
from crowdplan.training.runs import RunDirError

DVL_TINY = [
    "dvl.il_episodes=12",
    "dvl.il_epochs=2",
    "dvl.rl_episodes=12",
    "dvl.batches_per_episode=3",
    "dvl.validation_every=6",
    "dvl.validation_cases=3",
    "dvl.checkpoint_every=4",
    "dvl.memory_capacity=2000",
]
A2_TINY = [
    "a2cmp.il_episodes=6",
    "a2cmp.il_epochs=2",
    "a2cmp.rl_episodes=12",
    "a2cmp.validation_every=6",
    "a2cmp.validation_cases=3",
    "a2cmp.checkpoint_every=4",
    "a2cmp.memory_capacity=2000",
    "a2cmp.il_regret_coef=0",  # the GoalSeeker teacher has no action values
]


def test_epsilon_schedule():
    assert epsilon_at(0, 0.5, 0.1, 4000) == 0.5
    assert epsilon_at(2000, 0.5, 0.1, 4000) == pytest.approx(0.3)
    assert epsilon_at(4000, 0.5, 0.1, 4000) == 0.1
    assert epsilon_at(9000, 0.5, 0.1, 4000) == 0.1


class GoalSeeker:
    """Test teacher: full speed along the action heading nearest to the goal (always ends at goal or collision)."""

    name = "goal_seeker"

    def __init__(self):
        self.actions = ActionSet()

    def act(self, obs, rng):
        d = obs.robot[:, [T.R_GX, T.R_GY]] - obs.robot[:, [T.R_PX, T.R_PY]]
        h = np.round(np.arctan2(d[:, 1], d[:, 0]) / (2 * np.pi / 16)).astype(int) % 16
        idx = 1 + h * 5 + 4
        return PolicyOutput(self.actions.to_velocity(idx, obs.robot[:, T.R_VPREF]), idx)


class _Killed(Exception):
    pass


def _kill_at(trainer, episode):
    original = trainer.optimise

    def optimise(*args):
        if trainer.episode + 1 == episode:
            raise _Killed
        return original(*args)

    trainer.optimise = optimise


def _train_kill_resume_a2cmp(cfg, tmp_path):
    """Train straight through in tmp/a; kill at episode 6 in tmp/b and resume; the weights must match."""
    teacher = GoalSeeker()
    straight = A2CMPTrainer(cfg, tmp_path / "a", teacher=teacher, progress=False)
    straight.train()
    killed = A2CMPTrainer(cfg, tmp_path / "b", teacher=teacher, progress=False)
    _kill_at(killed, 6)
    with pytest.raises(_Killed):
        killed.train()
    resumed = A2CMPTrainer(cfg, tmp_path / "b", teacher=teacher, resume=True, progress=False)
    resumed.train()
    for p1, p2 in zip(straight.learner.parameters(), resumed.learner.parameters(), strict=True):
        assert torch.equal(p1, p2)
    return straight


@pytest.mark.parametrize("members,mirror", [(1, "off"), (1, "train"), (3, "decide"), (3, "train")])
def test_dvl_run_folder_and_resume_is_bit_identical(tmp_path, members, mirror):
    cfg = load_config(overrides=[*DVL_TINY, f"dvl.ensemble={members}", f"dvl.mirror={mirror}"])
    straight = DVLTrainer(cfg, tmp_path / "a", progress=False)
    straight.train()
    run = tmp_path / "a"
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in rows] == list(range(1, 13))
    assert {"reward", "return", "outcome", "time_s", "train/epsilon", "losses/value"} <= set(rows[0])
    assert [json.loads(x)["episode"] for x in (run / "validation.jsonl").read_text().splitlines()] == [0, 6, 12]
    assert (run / "config.toml").is_file() and (run / "checkpoints" / "best.safetensors").is_file()

    killed = DVLTrainer(cfg, tmp_path / "b", progress=False)
    _kill_at(killed, 7)
    with pytest.raises(_Killed):
        killed.train()
    resumed = DVLTrainer(cfg, tmp_path / "b", resume=True, progress=False)
    assert resumed.episode == 4  # the last checkpoint
    resumed.train()
    for w1, w2 in zip(straight.model.parameters(), resumed.model.parameters(), strict=True):
        np.testing.assert_array_equal(w1, w2)
    rows_b = [json.loads(line) for line in (tmp_path / "b" / "metrics.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in rows_b] == list(range(1, 13))
    assert rows_b == rows

    with pytest.raises(RunDirError, match="--resume"):
        DVLTrainer(cfg, run, progress=False)
    policy = load_policy("dvl", run)
    assert policy.name == "dvl" and policy.checkpoint_meta["kind"] == "dvl"
    assert policy.value_net.members == members
    # dvl.mirror: decisions that are validated and shipped mirror unless "off"; acting in training only for "train".
    assert policy.mirror == straight.greedy_policy().mirror == (mirror != "off")
    assert straight.policy().mirror == (mirror == "train")
    shipped = load_policy("dvl", run / "checkpoints" / "last.safetensors").value_net.parameters()
    for w1, w2 in zip(straight.model.parameters(), shipped, strict=True):
        np.testing.assert_array_equal(w1, w2)


@pytest.mark.parametrize("mirror", ["off", "decide", "train"])
def test_dvl_mirror_augments_minibatch_rows_only_when_it_trains(tmp_path, mirror, monkeypatch):
    import crowdplan.training.dvl as dvl_module

    calls = []
    original = dvl_module.mirror_features
    monkeypatch.setattr(dvl_module, "mirror_features", lambda x: calls.append(x.shape) or original(x))
    cfg = load_config(overrides=[*DVL_TINY, "dvl.rl_episodes=1", "dvl.validation_cases=0", f"dvl.mirror={mirror}"])
    trainer = DVLTrainer(cfg, tmp_path / "m", progress=False)
    trainer.imitation()
    trainer.optimise(2)
    # "train": the cached target values are mirror-averaged (the whole memory) and both minibatches are mirrored.
    assert len(calls) == (3 if mirror == "train" else 0)


@pytest.mark.parametrize("members,mirror", [(1, "decide"), (3, "train")])
def test_dvl_cached_target_values_are_the_target_networks_values_of_every_stored_next_state(tmp_path, members, mirror):
    over = ["dvl.target_update_episodes=5", "dvl.memory_capacity=300", f"dvl.ensemble={members}"]
    cfg = load_config(overrides=[*DVL_TINY, *over, f"dvl.mirror={mirror}"])
    trainer = DVLTrainer(cfg, tmp_path / "c", progress=False)
    trainer.train()  # syncs at 5 and 10, the ring buffer wraps
    assert len(trainer.memory) == 300 and trainer.next_values is not None
    s_next = trainer.memory.data["next_state"]
    expected = trainer._target_values(s_next, trainer.target.member_values).reshape(members, -1)
    np.testing.assert_allclose(trainer.next_values, expected, rtol=1e-5, atol=1e-6)
    # A resumed run reads the cache back instead of recomputing it.
    resumed = DVLTrainer(cfg, tmp_path / "c", resume=True, progress=False)
    np.testing.assert_array_equal(
        resumed.next_values[:, : len(resumed.memory)], trainer.next_values[:, trainer.memory.state_order()]
    )


@pytest.mark.parametrize(
    "update_per,optimizer", [("minibatch", "adam"), ("experience", "adam"), ("minibatch", "sgd"), ("experience", "sgd")]
)
def test_a2cmp_with_teacher_and_resume_is_bit_identical(tmp_path, update_per, optimizer):
    cfg = load_config(overrides=[*A2_TINY, f"a2cmp.update_per={update_per}", f"a2cmp.rl_optimizer={optimizer}"])
    straight = _train_kill_resume_a2cmp(cfg, tmp_path)
    assert straight.il_summary["demonstrations"] > 0
    pol = load_policy("a2cmp", tmp_path / "a")
    assert pol.name == "a2cmp"


def test_a2cmp_acting_side_by_side_resumes_bit_identically(tmp_path, monkeypatch):
    # Batches of up to 3 stop at the checkpoints (every 4): 0-2, 3, 4-6, 7, ...; the kill in episode 6
    # lands inside a batch, and the resumed run starts again from episode 4.
    counts = []
    original = A2CMPTrainer.act
    monkeypatch.setattr(A2CMPTrainer, "act", lambda self, count=1: counts.append(count) or original(self, count))
    cfg = load_config(overrides=[*A2_TINY, "a2cmp.act_batch=3"])
    straight = _train_kill_resume_a2cmp(cfg, tmp_path)
    assert counts[:6] == [3, 1, 3, 1, 3, 1]  # the unbroken run's batches
    rows = [json.loads(line) for line in (tmp_path / "a" / "metrics.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in rows] == list(range(1, 13)) and straight.episode == 12
    assert (tmp_path / "b" / "metrics.jsonl").read_text() == (tmp_path / "a" / "metrics.jsonl").read_text()


def test_a2cmp_without_imitation_needs_no_teacher(tmp_path):
    cfg = load_config(overrides=A2_TINY + ["a2cmp.imitation=false", "a2cmp.rl_episodes=5"])
    best = A2CMPTrainer(cfg, tmp_path / "noil", progress=False).train()
    assert best.is_file()
    assert json.loads((tmp_path / "noil" / "run.json").read_text())["algo"] == "a2cmp_noil"


@pytest.mark.parametrize("algo", ["dvl", "a2cmp"])
def test_store_keeps_an_episode_only_when_it_ends_at_the_goal_or_in_a_collision(tmp_path, algo):
    """Algorithm 1 line 8 as CrowdNav runs it, Algorithm 3 line 13: a timed-out episode is not stored."""
    import dataclasses

    cfg = load_config(overrides=DVL_TINY + A2_TINY + ["a2cmp.imitation=false"])
    trainer = (
        DVLTrainer(cfg, tmp_path, progress=False) if algo == "dvl" else A2CMPTrainer(cfg, tmp_path, progress=False)
    )
    rec = trainer.act(0.5) if algo == "dvl" else trainer.act()[0]
    trainer.store(dataclasses.replace(rec, outcome=T.Outcome.TIMEOUT))
    assert len(trainer.memory) == 0
    for outcome in (T.Outcome.SUCCESS, T.Outcome.COLLISION):
        trainer.store(dataclasses.replace(rec, outcome=outcome))
    assert len(trainer.memory) == 2 * rec.steps


def _tiny_dvl_teacher(cfg):
    from crowdplan.policies.dvl import DVLPolicy
    from crowdplan.policies.features import value_input_dim
    from crowdplan.policies.mlp import MLP

    # V = -(distance to goal): an untrained but goal-seeking teacher, so its demonstrations end.
    net = MLP(value_input_dim(cfg.sim.n_humans), (8,), np.random.default_rng(0))
    for p in (*net.weights, *net.biases):
        p[:] = 0.0
    net.weights[0][0, 0] = 1.0  # feature 0 is the distance to the goal
    net.weights[1][0, 0] = -1.0
    return DVLPolicy(net, ActionSet(cfg.actions), cfg.reward, cfg.sim)


def test_a2cmp_regret_imitation_scores_the_actor_labels_with_the_dvl_teacher(tmp_path):
    cfg = load_config(overrides=[*A2_TINY, "a2cmp.il_regret_coef=50", "a2cmp.rl_episodes=2"])
    trainer = A2CMPTrainer(cfg, tmp_path / "r", teacher=_tiny_dvl_teacher(cfg), progress=False)
    view = trainer.teacher_view()
    assert view.action_frame == "goal" and trainer.teacher.action_frame == "world"  # the teacher is not changed
    trainer.train()
    assert trainer.il_summary["expected_regret"] >= 0.0


def test_a2cmp_regret_imitation_needs_a_value_teacher(tmp_path):
    from crowdplan.errors import CrowdplanError

    cfg = load_config(overrides=[*A2_TINY, "a2cmp.il_regret_coef=50"])
    with pytest.raises(CrowdplanError, match="il_regret_coef"):
        A2CMPTrainer(cfg, tmp_path / "g", teacher=GoalSeeker(), progress=False).train()


def test_a2cmp_attention_trains_resumes_and_loads_for_another_crowd_size(tmp_path):
    cfg = load_config(overrides=[*A2_TINY, "a2cmp.encoder=attention", "sim.n_humans=2"])
    _train_kill_resume_a2cmp(cfg, tmp_path)
    pol = load_policy("a2cmp", tmp_path / "a")
    from crowdplan.rollout import cases_for, run_episodes

    five = load_config(overrides=["sim.n_humans=5"])
    recs = run_episodes(five, pol, cases_for("val", 2), np.random.default_rng(0))
    assert recs[0].extras["attention"].shape == (recs[0].steps, 5)


def test_a2cmp_warm_start_begins_rl_from_a_run_trained_on_another_crowd_size(tmp_path):
    from crowdplan.errors import CrowdplanError

    two = load_config(overrides=[*A2_TINY, "a2cmp.encoder=attention", "sim.n_humans=2", "a2cmp.rl_episodes=4"])
    A2CMPTrainer(two, tmp_path / "src", teacher=GoalSeeker(), progress=False).train()
    source = load_policy("a2cmp", tmp_path / "src")
    over = [*A2_TINY, "a2cmp.encoder=attention", "sim.n_humans=3", f"a2cmp.init_from={tmp_path / 'src'}"]
    cfg = load_config(overrides=[*over, "a2cmp.rl_episodes=0"])
    warm = A2CMPTrainer(cfg, tmp_path / "warm0", progress=False)  # no teacher: imitation is skipped
    assert warm.stage == "rl"
    assert warm.il_summary["source_humans"] == 2
    for p1, p2 in zip(source.net.parameters(), warm.behaviour.parameters(), strict=True):
        assert torch.equal(p1, p2)
    warm.train()  # zero RL episodes: the kept model is the source's, validated in the new crowd
    assert json.loads((tmp_path / "warm0" / "validation.jsonl").read_text().splitlines()[0])["episode"] == 0
    # A killed warm-started run resumes from its own checkpoint, not the source's weights again
    # (the helper passes a teacher; a warm start never asks it for demonstrations).
    assert _train_kill_resume_a2cmp(load_config(overrides=over), tmp_path).il_summary["warm_start"]
    mlp = load_config(overrides=[*A2_TINY, "sim.n_humans=3", f"a2cmp.init_from={tmp_path / 'src'}"])
    with pytest.raises(CrowdplanError, match="different network"):
        A2CMPTrainer(mlp, tmp_path / "bad", progress=False)
    assert not (tmp_path / "bad").exists()
    missing = load_config(overrides=[*over[:-1], f"a2cmp.init_from={tmp_path / 'nowhere'}"])
    with pytest.raises(CrowdplanError, match="does not exist"):
        A2CMPTrainer(missing, tmp_path / "missing", progress=False)
    assert not (tmp_path / "missing").exists()  # a bad start leaves no half-made run folder


def test_unicycle_dvl_trains_and_teaches_a2cmp_attention_which_loads_only_for_unicycle(tmp_path):
    from crowdplan.errors import CrowdplanError
    from crowdplan.policies.dvl import DVLPolicy
    from crowdplan.policies.features import value_input_dim
    from crowdplan.policies.mlp import MLP
    from crowdplan.policies.registry import make_policy
    from crowdplan.rollout import cases_for, run_episodes

    over = ["sim.kinematics=unicycle", "sim.n_humans=2"]
    cfg = load_config(overrides=[*DVL_TINY, *A2_TINY, *over, "a2cmp.encoder=attention", "a2cmp.il_regret_coef=50"])
    DVLTrainer(cfg, tmp_path / "dvl", progress=False).train()
    assert make_policy("dvl", cfg, tmp_path / "dvl").actions.relative
    # A tiny trained DVL rarely finishes an episode; a hand-set value (higher nearer the goal) does.
    net = MLP(value_input_dim(2), (1,), np.random.default_rng(0))
    net.weights[0][:] = 0.0
    net.weights[0][0, 0], net.biases[0][:], net.weights[1][:], net.biases[1][:] = -1.0, 10.0, 0.1, 0.0
    teacher = DVLPolicy(net, ActionSet(cfg.actions, cfg.sim), cfg.reward, cfg.sim)
    A2CMPTrainer(cfg, tmp_path / "a2", teacher=teacher, progress=False).train()
    pol = make_policy("a2cmp", cfg, tmp_path / "a2")
    demos = run_episodes(cfg, teacher, cases_for("test", 2), np.random.default_rng(0))
    for rec in demos:  # the teacher's actions are exactly the actor's labels: turns from the heading
        np.testing.assert_array_equal(pol.labels(rec.velocities, rec.robot[:-1]), rec.action_index)
    recs = run_episodes(cfg, pol, cases_for("test", 3), np.random.default_rng(0))  # the world checks every turn
    assert all(r.steps > 0 for r in recs)
    holonomic = load_config(overrides=["sim.n_humans=2"])
    with pytest.raises(CrowdplanError, match="trained for a unicycle robot"):
        make_policy("a2cmp", holonomic, tmp_path / "a2")


def test_sarl_trains_resumes_bit_identically_and_acts_in_another_crowd_size(tmp_path):
    from crowdplan.errors import CrowdplanError
    from crowdplan.policies.registry import make_policy
    from crowdplan.rollout import cases_for, run_episodes

    cfg = load_config(overrides=[*DVL_TINY, "dvl.value_net=attention", "sim.n_humans=2", "dvl.rl_episodes=8"])
    straight = DVLTrainer(cfg, tmp_path / "a", progress=False)
    straight.train()
    killed = DVLTrainer(cfg, tmp_path / "b", progress=False)
    _kill_at(killed, 6)
    with pytest.raises(_Killed):
        killed.train()
    resumed = DVLTrainer(cfg, tmp_path / "b", resume=True, progress=False)
    resumed.train()
    for w1, w2 in zip(straight.model.parameters(), resumed.model.parameters(), strict=True):
        np.testing.assert_array_equal(w1, w2)
    sarl = make_policy("sarl", cfg, tmp_path / "a")
    assert sarl.name == "sarl" and sarl.crowd_size_free
    four = load_config(overrides=["sim.n_humans=4"])
    rec = run_episodes(four, sarl, cases_for("val", 1), np.random.default_rng(0))[0]
    assert rec.extras["attention"].shape == (rec.steps, 4)
    np.testing.assert_allclose(rec.extras["attention"].sum(1), 1.0, rtol=1e-5)
    with pytest.raises(CrowdplanError, match="no shipped a2cmp weights for a unicycle robot"):
        make_policy("a2cmp", load_config(overrides=["sim.kinematics=unicycle"]))
    mlp_run = tmp_path / "mlp"
    DVLTrainer(load_config(overrides=[*DVL_TINY, "dvl.rl_episodes=2"]), mlp_run, progress=False).train()
    with pytest.raises(CrowdplanError, match="use --policy dvl"):
        make_policy("sarl", cfg, mlp_run)


def test_the_best_checkpoint_is_the_one_with_the_highest_validation_return():
    from crowdplan.training.common import better

    safe_slow = {"success_rate": 1.00, "mean_return": 0.320}
    fast = {"success_rate": 0.99, "mean_return": 0.331}
    assert better(fast, safe_slow) and not better(safe_slow, fast)
    assert better({"success_rate": 1.0, "mean_return": 0.331}, fast)  # ties go to success
    assert better(safe_slow, None)


def test_a2cmp_stops_with_a_one_line_error_when_its_loss_is_not_finite(tmp_path, monkeypatch):
    """A diverged run (SGD at too large a step overflows the weights) stops instead of acting on NaN for hours."""
    from crowdplan.training.common import TrainingDiverged

    cfg = load_config(overrides=A2_TINY + ["a2cmp.imitation=false", "a2cmp.rl_episodes=4", "a2cmp.checkpoint_every=1"])
    trainer = A2CMPTrainer(cfg, tmp_path / "nan", progress=False)
    calls = {"n": 0}
    real = trainer.optimise

    def optimise():
        calls["n"] += 1
        out = real()
        return {**out, "losses/critic": float("nan")} if calls["n"] == 3 else out

    monkeypatch.setattr(trainer, "optimise", optimise)
    with pytest.raises(TrainingDiverged, match=r"diverged at episode 3: losses/critic is nan; .*a2cmp.lr"):
        trainer.train()
    assert (tmp_path / "nan" / "checkpoints" / "last.safetensors").is_file()  # the episode-2 checkpoint stays
