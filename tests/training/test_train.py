"""The library entry: an A2CMP run keeps the teacher it started with, across resumes."""

import json

import numpy as np
import pytest
import torch

from crowdplan.config import load_config
from crowdplan.training import imitation
from crowdplan.training.runs import RunDirError
from crowdplan.training.train import train

DVL = [
    "dvl.il_episodes=4",
    "dvl.il_epochs=1",
    "dvl.rl_episodes=2",
    "dvl.batches_per_episode=2",
    "dvl.validation_every=2",
    "dvl.validation_cases=2",
    "dvl.checkpoint_every=2",
    "dvl.memory_capacity=500",
]
A2 = [
    "a2cmp.il_episodes=3",
    "a2cmp.il_epochs=1",
    "a2cmp.rl_episodes=4",
    "a2cmp.validation_every=2",
    "a2cmp.validation_cases=2",
    "a2cmp.checkpoint_every=2",
    "a2cmp.memory_capacity=500",
]


class _Stop(Exception):
    pass


def _weights(run):
    from safetensors.torch import load_file

    return load_file(str(run / "checkpoints" / "last.safetensors"))


@pytest.fixture(scope="module")
def teachers(tmp_path_factory):
    """Two tiny DVL runs of different seeds: two different teachers."""
    root = tmp_path_factory.mktemp("teachers")
    for seed in (0, 1):
        train("dvl", load_config(overrides=[*DVL, f"seed={seed}"]), root / f"dvl{seed}", False, False, None, False)
    return root / "dvl0", root / "dvl1"


def test_a2cmp_resume_without_teacher_uses_the_recorded_one(tmp_path, teachers, monkeypatch):
    cfg = load_config(overrides=[*DVL, *A2])
    straight = tmp_path / "a"
    train("a2cmp", cfg, straight, False, False, str(teachers[1]), False)
    info = json.loads((straight / "run.json").read_text())["teacher"]
    assert info["path"].endswith("dvl1/checkpoints/best.safetensors") and len(info["sha256"]) == 64

    killed = tmp_path / "b"
    original = imitation.imitate_actor_critic
    monkeypatch.setattr("crowdplan.training.a2cmp.imitate_actor_critic", lambda *a, **k: (_ for _ in ()).throw(_Stop()))
    with pytest.raises(_Stop):  # killed in imitation: before any checkpoint
        train("a2cmp", cfg, killed, False, False, str(teachers[1]), False)
    monkeypatch.setattr("crowdplan.training.a2cmp.imitate_actor_critic", original)
    train("a2cmp", cfg, killed, True, False, None, False)  # no --teacher: the recorded one, not the shipped DVL
    a, b = _weights(straight), _weights(killed)
    assert a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k], b[k]), k


def test_a2cmp_resume_refuses_a_conflicting_teacher(tmp_path, teachers):
    cfg = load_config(overrides=[*DVL, *A2])
    run = tmp_path / "run"
    train("a2cmp", cfg, run, False, False, str(teachers[0]), False)
    with pytest.raises(RunDirError, match="not the teacher"):
        train("a2cmp", cfg, run, True, False, str(teachers[1]), False)
    train("a2cmp", cfg, run, True, False, str(teachers[0]), False)  # the same teacher is fine


def test_a2cmp_resume_says_when_the_recorded_teacher_changed(tmp_path, teachers):
    import shutil

    cfg = load_config(overrides=[*DVL, *A2])
    moved = tmp_path / "dvl"
    shutil.copytree(teachers[0], moved)
    run = tmp_path / "run"
    train("a2cmp", cfg, run, False, False, str(moved), False)
    (run / "checkpoints" / "last.safetensors").unlink()  # imitation still to do on resume
    (moved / "checkpoints" / "best.safetensors").write_bytes(
        (teachers[1] / "checkpoints" / "best.safetensors").read_bytes()
    )
    with pytest.raises(RunDirError, match="missing or has changed"):
        train("a2cmp", cfg, run, True, False, None, False)


def test_imitation_from_a_teacher_that_always_times_out_uses_its_timeouts(tmp_path):
    """The quick pipeline's barely trained DVL may never reach the goal; A2CMP must still start."""
    from crowdplan.envs.actions import ActionSet
    from crowdplan.policies.base import PolicyOutput
    from crowdplan.training.a2cmp import A2CMPTrainer
    from crowdplan.types import R_VPREF

    class Stander:
        name = "stander"

        def __init__(self):
            self.actions = ActionSet()

        def act(self, obs, rng):
            idx = np.zeros(len(obs.robot), dtype=np.int64)  # action 0: stop
            return PolicyOutput(self.actions.to_velocity(idx, obs.robot[:, R_VPREF]), idx)

    cfg = load_config(overrides=[*A2, "a2cmp.il_regret_coef=0", "sim.n_humans=1", "sim.time_limit_s=3"])
    trainer = A2CMPTrainer(cfg, tmp_path / "run", teacher=Stander(), progress=False)
    trainer.train()
    assert trainer.il_summary["timeouts_only"] is True and trainer.il_summary["demonstrations"] == 3
