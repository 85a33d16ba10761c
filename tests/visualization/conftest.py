"""Tiny recorded episodes shared by the visualization tests (ORCA, 3 humans, 4 s limit: 16 steps at most)."""

import dataclasses

import numpy as np
import pytest

from crowdplan.config import load_config
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.rollout import cases_for, run_episodes
from crowdplan.types import Outcome

TINY = ["sim.n_humans=3", "sim.time_limit_s=4.0"]


@pytest.fixture(scope="session")
def tiny_cfg():
    return load_config(overrides=TINY)


@pytest.fixture(scope="session")
def records(tiny_cfg):
    return run_episodes(tiny_cfg, OrcaPolicy(tiny_cfg.orca), cases_for("test", 4), np.random.default_rng(0))


@pytest.fixture
def with_extras(records):
    """A record carrying the extras a value/attention policy would record, and discrete actions."""
    rec = records[0]
    rng = np.random.default_rng(1)
    values = rng.normal(size=(rec.steps, 81))
    probs = np.exp(values) / np.exp(values).sum(axis=1, keepdims=True)
    attention = rng.dirichlet(np.ones(rec.humans.shape[1]), size=rec.steps)
    return dataclasses.replace(
        rec,
        action_index=values.argmax(axis=1),
        extras={"action_values": values, "action_probs": probs, "attention": attention},
    )


@pytest.fixture
def collided(records):
    return dataclasses.replace(records[1], outcome=Outcome.COLLISION)
