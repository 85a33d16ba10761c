"""The policy and value-network protocols: every implementation satisfies them, so callers need no probes."""

import numpy as np
import pytest

from crowdplan.envs.actions import ActionSet
from crowdplan.policies.attention_value import AttentionValue
from crowdplan.policies.base import ActionValuePolicy, Policy, ValueNet
from crowdplan.policies.ensemble_value import EnsembleMLP
from crowdplan.policies.features import value_input_dim
from crowdplan.policies.mlp import MLP
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.policies.straight import StraightLinePolicy

D = value_input_dim(2)


@pytest.mark.parametrize(
    ("net", "members", "free", "arch"),
    [
        (MLP(D, (8, 4), np.random.default_rng(0)), 1, False, None),
        (EnsembleMLP(D, (8, 4), 3, np.random.default_rng(0)), 3, False, None),
        (AttentionValue(np.random.default_rng(0), (8, 4), (4, 4), (4, 2), (6, 3)), 1, True, dict),
    ],
    ids=["mlp", "ensemble", "attention"],
)
def test_every_value_network_follows_the_value_net_protocol(net, members, free, arch):
    assert isinstance(net, ValueNet)
    assert net.members == members and net.crowd_size_free is free
    assert (net.architecture() is None) if arch is None else isinstance(net.architecture(), arch)
    x = np.random.default_rng(1).normal(size=(5, D)).astype(np.float32)
    per_member = net.member_values(x)
    assert per_member.shape == (members, 5)
    np.testing.assert_allclose(per_member.mean(axis=0), net(x), rtol=1e-5, atol=1e-6)


def test_only_value_based_policies_are_action_value_policies():
    from crowdplan.config import load_config
    from crowdplan.policies.dvl import DVLPolicy

    cfg = load_config(overrides=["sim.n_humans=2"])
    dvl = DVLPolicy(MLP(D, (4,), np.random.default_rng(0)), ActionSet(), cfg.reward, cfg.sim, name="teacher")
    assert isinstance(dvl, ActionValuePolicy) and isinstance(dvl.in_frame("goal"), ActionValuePolicy)
    assert dvl.name == "teacher" and dvl.crowd == "exact" and dvl.checkpoint_meta is None
    for other in (OrcaPolicy(), StraightLinePolicy()):
        assert isinstance(other, Policy) and not isinstance(other, ActionValuePolicy)
