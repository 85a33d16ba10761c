"""Imitation's numpy minibatch steps against the torch loop they replace (same maths, same minibatches)."""

import copy

import numpy as np
import pytest
import torch

from crowdplan.policies.attention import AttentionActorCritic
from crowdplan.policies.networks import ActorCritic
from crowdplan.training import imitation
from crowdplan.training.imitation import imitate_actor_critic


def _data(rng, n=230, d=14, n_actions=81):
    regret = rng.exponential(0.05, size=(n, n_actions)).astype(np.float32)
    action = rng.integers(0, n_actions, size=n).astype(np.int64)
    regret[np.arange(n), action] = 0.0  # the teacher's own choice has no regret
    return {
        "state": rng.normal(size=(n, d)).astype(np.float32),
        "action": action,
        "value": rng.normal(scale=0.5, size=n).astype(np.float32),
        "regret": regret,
    }


def _both(monkeypatch, regret_coef, epochs=3):
    torch.manual_seed(0)
    net = ActorCritic(14)
    twin = copy.deepcopy(net)
    data = _data(np.random.default_rng(4))
    got = imitate_actor_critic(net, data, epochs, 0.01, 32, 0.5, np.random.default_rng(7), regret_coef=regret_coef)
    with monkeypatch.context() as m:
        m.setattr(imitation, "supported", lambda *_: False)  # the torch loop
        want = imitate_actor_critic(twin, data, epochs, 0.01, 32, 0.5, np.random.default_rng(7), regret_coef)
    return net, twin, got, want


@pytest.mark.parametrize("regret_coef", [0.0, 50.0])
def test_numpy_epochs_follow_the_torch_epochs(monkeypatch, regret_coef):
    net, twin, got, want = _both(monkeypatch, regret_coef)
    assert len(got) == len(want) == 3
    for g, w in zip(got, want, strict=True):
        assert g.keys() == w.keys()
        for k in w:
            assert g[k] == pytest.approx(w[k], rel=1e-4, abs=1e-6), k
    torch.manual_seed(0)
    start = ActorCritic(14)  # the weights both runs started from
    moved = max(float((p - q).detach().abs().max()) for p, q in zip(net.parameters(), start.parameters(), strict=True))
    assert moved > 1e-3  # the steps did change the weights
    for p, q in zip(net.parameters(), twin.parameters(), strict=True):
        np.testing.assert_allclose(p.detach().numpy(), q.detach().numpy(), rtol=1e-4, atol=1e-6)
    assert ("expected_regret" in got[0]) == (regret_coef > 0)


def test_the_regret_term_changes_the_steps(monkeypatch):
    a, _, _, _ = _both(monkeypatch, 0.0, epochs=1)
    b, _, _, _ = _both(monkeypatch, 50.0, epochs=1)
    assert not torch.equal(a.actor.weight, b.actor.weight)


def test_the_attention_trunk_keeps_the_torch_loop(monkeypatch):
    calls = []
    monkeypatch.setattr(imitation, "_imitate_in_numpy", lambda *a, **k: calls.append(1))
    net = AttentionActorCritic()
    data = _data(np.random.default_rng(1), n=20, d=9 + 5 * 2)
    imitate_actor_critic(net, data, 1, 0.01, 8, 0.5, np.random.default_rng(0))
    assert not calls
