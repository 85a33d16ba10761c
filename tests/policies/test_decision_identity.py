"""The shipped DVL and SARL decide as the plain forward pass would: speed work changed no decision.

The networks apply bias and ReLU in place (policies/mlp.py). The reference here is the plain
spelling, ``h @ w + b`` then ``np.maximum(h, 0.0)`` on fresh arrays, patched in for the same
states. DVL's action values must be bit-identical. SARL acts through a regrouped forward
(policies/attention_acting.py) whose float32 sums run in another order, so its action values
must agree to 1e-5 and every greedy choice must be the same.
"""

import numpy as np
import pytest

from crowdplan.config import load_config
from crowdplan.policies import attention_value, ensemble_value
from crowdplan.policies.base import Observation
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.policies.registry import make_policy
from crowdplan.rollout import cases_for, run_episodes


def plain_dense_forward(weights, biases, h, last_relu):
    acts = [h]
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        h = h @ w + b
        if i < len(weights) - 1 or last_relu:
            h = np.maximum(h, 0.0)
        acts.append(h)
    return h, acts


def plain_member_forward(self, m, h, acts=None):
    for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
        if acts is not None:
            acts.append(h)
        h = h @ w[m] + b[m]
        if i < len(self.weights) - 1:
            h = np.maximum(h, 0.0)
    return h[:, 0]


@pytest.fixture(scope="module")
def observations():
    cfg = load_config()
    recs = run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", 2), np.random.default_rng(0))
    return [Observation(r.robot[t : t + 1], r.humans[t : t + 1], cfg.sim.time_step_s) for r in recs for t in (0, 5, 12)]


def plain_attention_call(self, x):
    """SARL's training forward (the plain spelling patched in), as the value of acting."""
    x = np.asarray(x, dtype=np.float32)
    v, _ = self._forward(x.reshape(-1, x.shape[-1]))
    return v.reshape(x.shape[:-1])


@pytest.mark.parametrize("name", ["dvl", "sarl"])
def test_shipped_action_values_are_those_of_the_plain_forward_pass(name, observations, monkeypatch):
    policy = make_policy(name, load_config())
    fast = [policy.action_values(o) for o in observations]
    monkeypatch.setattr(attention_value, "dense_forward", plain_dense_forward)
    monkeypatch.setattr(attention_value.AttentionValue, "__call__", plain_attention_call)
    monkeypatch.setattr(ensemble_value.EnsembleMLP, "_member_forward", plain_member_forward)
    plain = [policy.action_values(o) for o in observations]
    for f, p in zip(fast, plain, strict=True):
        if name == "dvl":
            assert f.tobytes() == p.tobytes()
        else:
            np.testing.assert_allclose(f, p, rtol=1e-5, atol=1e-6)
        assert np.argmax(f, axis=1).tolist() == np.argmax(p, axis=1).tolist()
