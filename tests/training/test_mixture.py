"""Training among obstacles and across the suite's worlds: map_aware, mixture and init_from (A2CMP and SARL)."""

import dataclasses
import json

import numpy as np
import pytest
import torch

from crowdplan import types as T
from crowdplan.config import load_config
from crowdplan.errors import CrowdplanError
from crowdplan.evaluation.benchmark import CELLS
from crowdplan.policies.attention_value import N_HUMAN, N_SELF
from crowdplan.policies.base import Observation
from crowdplan.policies.features import HUMAN_FEATURES, value_input_dim
from crowdplan.policies.loading import load_policy
from crowdplan.policies.map_aware import MapAware
from crowdplan.training.a2cmp import A2CMPTrainer
from crowdplan.training.dvl import DVLTrainer
from crowdplan.training.mixture import Mixture
from crowdplan.types import joint_state_dim

A2_TINY = [
    "a2cmp.rl_episodes=12",
    "a2cmp.validation_every=6",
    "a2cmp.validation_cases=3",
    "a2cmp.checkpoint_every=4",
    "a2cmp.memory_capacity=2000",
]
AWARE = [*A2_TINY, "a2cmp.encoder=attention", "a2cmp.map_aware=true", "a2cmp.imitation=false"]
CORRIDOR = [*AWARE, "world.scene=corridor", "sim.n_humans=2"]


def test_the_mixture_is_the_suite_with_training_radii_and_draws_cells_by_seed_and_episode():
    mix = Mixture(load_config(overrides=["seed=3"]))
    assert mix.names == list(CELLS)
    radii = {n: c.world.human_radius_range for n, c in zip(mix.names, mix.configs, strict=True)}
    assert radii.pop("circle-mix-groups-10") == (0.25, 0.4)  # the cell's own range
    assert set(radii.values()) == {(0.3, 0.5)}
    assert mix.entities == 20  # the 20-human crossing (obstacle scenes: at most 10 humans + 4 edges)
    draws = [mix.pick(i) for i in range(600)]
    same, other = Mixture(load_config(overrides=["seed=3"])), Mixture(load_config(overrides=["seed=4"]))
    assert draws == [same.pick(i) for i in range(600)]
    assert set(draws) == set(range(len(CELLS)))
    assert draws != [other.pick(i) for i in range(600)]


def test_a_map_aware_run_learns_from_what_the_network_saw_resumes_bit_identically_and_loads_wrapped(tmp_path):
    cfg = load_config(overrides=CORRIDOR)
    straight = A2CMPTrainer(cfg, tmp_path / "a", progress=False)
    assert straight.width == joint_state_dim(2 + 4)  # two humans and four obstacle edges
    straight.train()
    killed = A2CMPTrainer(cfg, tmp_path / "b", progress=False)
    optimise = killed.optimise

    def dies_at_episode_6():
        if killed.episode + 1 == 6:
            raise KeyboardInterrupt
        return optimise()

    killed.optimise = dies_at_episode_6
    with pytest.raises(KeyboardInterrupt):
        killed.train()
    resumed = A2CMPTrainer(cfg, tmp_path / "b", resume=True, progress=False)
    resumed.train()
    for p1, p2 in zip(straight.learner.parameters(), resumed.learner.parameters(), strict=True):
        assert torch.equal(p1, p2)
    policy = load_policy("a2cmp", tmp_path / "a")
    assert isinstance(policy, MapAware)
    # a stored state is the view the network acted on: its padding rows (radius < 0) fill no real slot
    states = straight.memory.all()["state"]
    radii = states[:, T.ROBOT_DIM + T.H_RADIUS :: T.HUMAN_DIM]
    assert len(states) and np.all(radii >= 0)


@pytest.mark.parametrize("aware", [False, True])
def test_store_timeouts_keeps_a_timed_out_episode_truncated_not_terminal(tmp_path, aware):
    over = CORRIDOR if aware else [*A2_TINY, "a2cmp.imitation=false"]
    cfg = load_config(overrides=[*over, "a2cmp.store_timeouts=true"])
    trainer = A2CMPTrainer(cfg, tmp_path, progress=False)
    (rec,) = trainer.act()
    timeout = dataclasses.replace(rec, outcome=T.Outcome.TIMEOUT)
    trainer.store(timeout)
    # through MapAware the last step goes (its next state was never shown); otherwise it bootstraps from it
    kept = rec.steps - 1 if aware else rec.steps
    assert len(trainer.memory) == kept
    tr = trainer._transitions(timeout)
    assert not tr["done"].any()
    with torch.no_grad():
        last_value = float(trainer.learner(torch.from_numpy(tr["next_state"][-1:]))[1][0])
    last = trainer.memory.all()["target"][kept - 1]
    assert last == pytest.approx(tr["reward"][-1] + tr["discount"][-1] * last_value, rel=1e-5, abs=1e-6)


def test_a_suite_mixture_run_draws_each_episode_in_a_cell_and_validates_in_every_cell(tmp_path):
    cfg = load_config(
        overrides=[*AWARE, "a2cmp.mixture=suite", "a2cmp.rl_episodes=3", f"a2cmp.validation_cases={len(CELLS)}"]
    )
    trainer = A2CMPTrainer(cfg, tmp_path / "mix", progress=False)
    trainer.train()
    rows = [json.loads(line) for line in (tmp_path / "mix" / "metrics.jsonl").read_text().splitlines()]
    assert [r["cell"] for r in rows] == [trainer.mixture.names[trainer.mixture.pick(i)] for i in range(3)]
    val = json.loads((tmp_path / "mix" / "validation.jsonl").read_text().splitlines()[0])
    assert 0.0 <= val["success_rate"] <= 1.0 and np.isfinite(val["mean_return"])
    assert sorted(val["cells"]) == sorted(CELLS)  # each cell's success, one case each here
    assert val["success_rate"] == pytest.approx(np.mean(list(val["cells"].values())))


def test_a_mixture_acts_a_batch_cell_by_cell_and_returns_it_in_episode_order(tmp_path):
    cfg = load_config(overrides=[*AWARE, "a2cmp.mixture=suite", "a2cmp.act_batch=12"])
    trainer = A2CMPTrainer(cfg, tmp_path, progress=False)
    cells = [trainer.mixture.pick(i) for i in range(12)]
    assert len(set(cells)) < 12  # some cell holds several episodes, which act side by side
    recs = trainer.act(12)
    policy = trainer.policy("sample", trainer.behaviour)
    for i, (rec, cell) in enumerate(zip(recs, cells, strict=True)):
        (alone,) = trainer.mixture.run(policy, i, 1, trainer.stream, np.random.default_rng(0))
        assert rec.humans.shape[1] == trainer.mixture.configs[cell].sim.n_humans
        np.testing.assert_array_equal(rec.robot[0], alone.robot[0])  # episode i's own case, in its own cell
        np.testing.assert_array_equal(rec.humans[0], alone.humans[0])


DVL_TINY = [
    "dvl.rl_episodes=12",
    "dvl.batches_per_episode=3",
    "dvl.validation_every=6",
    "dvl.validation_cases=3",
    "dvl.checkpoint_every=4",
    "dvl.memory_capacity=2000",
]
SARL_AWARE = [
    *DVL_TINY,
    "dvl.value_net=attention",
    "dvl.init_from=sarl",
    "dvl.map_aware=true",
    "dvl.heading_feature=false",  # MapAware hides it
]


def test_a_sarl_warm_start_copies_the_start_and_a_different_network_is_a_one_line_error(tmp_path):
    trainer = DVLTrainer(load_config(overrides=SARL_AWARE), tmp_path / "ok", progress=False)
    start = load_policy("dvl", "sarl").value_net
    for p, q, t in zip(trainer.model.parameters(), start.parameters(), trainer.target.parameters(), strict=True):
        np.testing.assert_array_equal(p, q)
        np.testing.assert_array_equal(t, q)
    assert trainer.stage == "rl" and trainer.il_summary["warm_start"] == "sarl"
    with pytest.raises(CrowdplanError, match=r"^dvl.init_from='dvl' is a different network from this run's"):
        DVLTrainer(load_config(overrides=[*SARL_AWARE, "dvl.init_from=dvl"]), tmp_path / "bad", progress=False)
    assert not (tmp_path / "bad").exists()  # refused before any folder was made


def test_a_map_aware_sarl_run_learns_from_padded_views_resumes_bit_identically_and_loads_wrapped(tmp_path):
    cfg = load_config(overrides=[*SARL_AWARE, "world.scene=corridor", "sim.n_humans=2", "dvl.rl_episodes=8"])
    straight = DVLTrainer(cfg, tmp_path / "a", progress=False)
    assert straight.width == value_input_dim(2 + 4)  # two humans and four obstacle edges
    straight.train()
    killed = DVLTrainer(cfg, tmp_path / "b", progress=False)
    optimise = killed.optimise

    def dies_at_episode_6(n):
        if killed.episode + 1 == 6:
            raise KeyboardInterrupt
        return optimise(n)

    killed.optimise = dies_at_episode_6
    with pytest.raises(KeyboardInterrupt):
        killed.train()
    resumed = DVLTrainer(cfg, tmp_path / "b", resume=True, progress=False)
    resumed.train()
    for p, q in zip(straight.model.parameters(), resumed.model.parameters(), strict=True):
        np.testing.assert_array_equal(p, q)
    policy = load_policy("dvl", tmp_path / "a")
    assert isinstance(policy, MapAware)
    states = straight.memory.all()["state"]
    radii = states[:, N_SELF + HUMAN_FEATURES.index("radius") :: N_HUMAN]
    assert len(states) and np.all(radii >= 0)  # six entities fill all six slots: no padding here


def test_a_sarl_suite_mixture_run_pads_to_the_widest_cell_and_validates_in_every_cell(tmp_path):
    over = [*SARL_AWARE, "dvl.mixture=suite", "dvl.rl_episodes=4", f"dvl.validation_cases={len(CELLS)}"]
    over.append("dvl.store_timeouts=true")  # every episode is stored, whatever its outcome
    trainer = DVLTrainer(load_config(overrides=over), tmp_path / "mix", progress=False)
    assert trainer.width == value_input_dim(trainer.mixture.entities)
    trainer.train()
    cells = [trainer.mixture.configs[trainer.mixture.pick(i)].sim.n_humans for i in range(4)]
    rows = [json.loads(line) for line in (tmp_path / "mix" / "metrics.jsonl").read_text().splitlines()]
    assert [r["cell"] for r in rows] == [trainer.mixture.names[trainer.mixture.pick(i)] for i in range(4)]
    val = json.loads((tmp_path / "mix" / "validation.jsonl").read_text().splitlines()[0])
    assert sorted(val["cells"]) == sorted(CELLS)
    states = trainer.memory.all()["state"]
    radii = states[:, N_SELF + HUMAN_FEATURES.index("radius") :: N_HUMAN]
    assert min(cells) + 4 < trainer.mixture.entities  # some episode's cell shows fewer entities than the widest
    assert len(states) and (radii < 0).any()  # so its views end in rows of no one


@pytest.mark.parametrize("aware", [False, True])
def test_dvl_store_timeouts_keeps_a_timed_out_episode_truncated_not_terminal(tmp_path, aware):
    over = [*SARL_AWARE, "world.scene=corridor", "sim.n_humans=2"] if aware else DVL_TINY
    for keep in (False, True):
        cfg = load_config(overrides=[*over, f"dvl.store_timeouts={str(keep).lower()}"])
        trainer = DVLTrainer(cfg, tmp_path / str(keep), progress=False)
        rec = trainer.act(0.0)
        timeout = dataclasses.replace(rec, outcome=T.Outcome.TIMEOUT)
        trainer.store(timeout)
        # through MapAware the last step goes (its next state was never shown); otherwise it bootstraps from it
        assert len(trainer.memory) == (0 if not keep else rec.steps - 1 if aware else rec.steps)
    stored = trainer.memory.all()
    assert not stored["done"].any() and stored["state"].shape[1] == trainer.width


def test_the_shipped_sarl_robust_acts_through_map_aware_without_a_heading():
    from crowdplan.config import Config
    from crowdplan.policies.dvl import DVLPolicy
    from crowdplan.policies.registry import make_policy

    policy = make_policy("sarl_robust", Config())
    assert isinstance(policy, MapAware) and isinstance(policy.inner, DVLPolicy)
    assert policy.inner.crowd_size_free and not policy.inner.heading


def test_a_unicycle_scene_gets_the_shipped_robust_unicycle_planner_with_its_heading():
    from crowdplan.evaluation.runner import evaluate
    from crowdplan.policies.registry import make_policy

    cfg = load_config(overrides=["sim.kinematics=unicycle", "world.scene=corridor", "sim.n_humans=2"])
    policy = make_policy("a2cmp_robust", cfg)
    assert isinstance(policy, MapAware) and policy.actions.kinematics == "unicycle"
    robot = np.array([[0.0, -4.0, 0.0, 0.0, 0.3, 0.0, 4.0, 1.0, 0.4]])  # heading 0.4 rad, goal straight up
    obs = Observation(robot, np.zeros((1, 0, 5)), 0.25, max_turn_rad=np.pi / 4)
    assert policy.view(obs).robot[0, T.R_THETA] == 0.4  # a unicycle's heading is its real orientation: kept
    assert evaluate(cfg, policy, episodes=2).summary["episodes"] == 2
