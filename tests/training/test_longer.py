"""A finished run resumed with more RL episodes is the run the longer schedule makes from the start."""

import json

import numpy as np
import pytest
import torch

from crowdplan.cli.main import main
from crowdplan.config import load_config
from crowdplan.config.legacy import load_stored_config
from crowdplan.training.a2cmp import A2CMPTrainer
from crowdplan.training.dvl import DVLTrainer
from crowdplan.training.longer import ScheduleError, with_rl_episodes

DVL_TINY = [
    "dvl.il_episodes=4",
    "dvl.il_epochs=1",
    "dvl.batches_per_episode=2",
    "dvl.validation_every=6",
    "dvl.validation_cases=2",
    "dvl.checkpoint_every=4",
    "dvl.memory_capacity=1000",
]
# Batches of up to 3 episodes act side by side and stop at the checkpoints (every 4), as in a longer run.
A2_TINY = [
    "a2cmp.imitation=false",
    "a2cmp.act_batch=3",
    "a2cmp.validation_every=6",
    "a2cmp.validation_cases=2",
    "a2cmp.checkpoint_every=4",
    "a2cmp.memory_capacity=1000",
]


def _lengthen(trainer_cls, algo, over, tmp_path):
    straight = trainer_cls(load_config(overrides=[*over, f"{algo}.rl_episodes=12"]), tmp_path / "a", progress=False)
    straight.train()
    short = tmp_path / "b"
    trainer_cls(load_config(overrides=[*over, f"{algo}.rl_episodes=8"]), short, progress=False).train()
    cfg = with_rl_episodes(load_stored_config(short / "config.toml"), algo, 12)
    longer = trainer_cls(cfg, short, resume=True, progress=False)
    assert longer.episode == 8
    longer.train()
    assert (short / "validation.jsonl").read_text() == (tmp_path / "a" / "validation.jsonl").read_text()
    assert getattr(load_stored_config(short / "config.toml"), algo).rl_episodes == 12
    assert f"{algo}.rl_episodes raised from 8 to 12" in json.loads((short / "run.json").read_text())["command"]
    return straight, longer


def test_a_dvl_run_lengthened_on_resume_is_the_longer_run(tmp_path):
    straight, longer = _lengthen(DVLTrainer, "dvl", DVL_TINY, tmp_path)
    for w1, w2 in zip(straight.model.parameters(), longer.model.parameters(), strict=True):
        np.testing.assert_array_equal(w1, w2)


def test_an_a2cmp_run_lengthened_on_resume_is_the_longer_run(tmp_path):
    straight, longer = _lengthen(A2CMPTrainer, "a2cmp", A2_TINY, tmp_path)
    for p1, p2 in zip(straight.learner.parameters(), longer.learner.parameters(), strict=True):
        assert torch.equal(p1, p2)


def test_a_lengthened_a2cmp_run_says_when_its_acting_batches_differ_from_the_longer_runs(tmp_path, capsys):
    run = tmp_path / "r"
    A2CMPTrainer(load_config(overrides=[*A2_TINY, "a2cmp.rl_episodes=6"]), run, progress=False).train()
    A2CMPTrainer(with_rl_episodes(load_stored_config(run / "config.toml"), "a2cmp", 12), run, resume=True)
    assert "acts in other batches than a run of 12 from the start would" in capsys.readouterr().err
    command = json.loads((run / "run.json").read_text())["command"]
    assert command.endswith("(not the run of 12 from the start: its acting batches ended at episode 6)")


def test_a_resume_cannot_shorten_a_run_or_change_other_settings(tmp_path):
    run = tmp_path / "r"
    DVLTrainer(load_config(overrides=[*DVL_TINY, "dvl.rl_episodes=4"]), run, progress=False).train()
    stored = (run / "config.toml").read_text()
    with pytest.raises(ScheduleError, match=r"runs 4 RL episodes; a resume can lengthen the schedule, not shorten"):
        DVLTrainer(load_config(overrides=[*DVL_TINY, "dvl.rl_episodes=2"]), run, resume=True, progress=False)
    other = load_config(overrides=[*DVL_TINY, "dvl.rl_episodes=6", "dvl.rl_lr=0.5"])
    with pytest.raises(ScheduleError, match=r"differ from .* in more than dvl.rl_episodes"):
        DVLTrainer(other, run, resume=True, progress=False)
    assert (run / "config.toml").read_text() == stored  # nothing recorded by a refused resume
    DVLTrainer(load_stored_config(run / "config.toml"), run, resume=True, progress=False)  # and the lock was freed


def test_the_cli_lengthens_only_a_resumed_run(tmp_path, capsys):
    assert main(["train", "dvl", "--rl-episodes", "10", "--out", str(tmp_path / "new")]) == 2
    assert capsys.readouterr().err.strip() == (
        "crowdplan: error: --rl-episodes lengthens a resumed run; for a new one pass --set dvl.rl_episodes=10"
    )
    assert not (tmp_path / "new").exists()
    run = tmp_path / "r"
    DVLTrainer(load_config(overrides=[*DVL_TINY, "dvl.rl_episodes=4"]), run, progress=False).train()
    assert main(["train", "dvl", "--resume", str(run), "--rl-episodes", "3", "--quiet"]) == 2
    assert "a resume can lengthen the schedule, not shorten it" in capsys.readouterr().err
    assert main(["train", "dvl", "--resume", str(run), "--rl-episodes", "6", "--quiet"]) == 0
    rows = (run / "metrics.jsonl").read_text().splitlines()
    assert [json.loads(r)["episode"] for r in rows] == list(range(1, 7))
