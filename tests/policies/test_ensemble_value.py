import numpy as np
import pytest

from crowdplan.policies.ensemble_value import EnsembleMLP
from crowdplan.policies.mlp import MLP


def _members_as_mlps(ens: EnsembleMLP) -> list[MLP]:
    out = []
    for k in range(ens.members):
        m = MLP(ens.input_dim, ens.hidden_sizes, np.random.default_rng(0))
        m.load_state_dict({n: v[k] for n, v in ens.state_dict().items()})
        out.append(m)
    return out


def test_value_is_the_mean_of_the_members():
    ens = EnsembleMLP(7, (6, 5), 3, np.random.default_rng(1))
    x = np.random.default_rng(2).normal(size=(4, 9, 7)).astype(np.float32)
    solo = np.stack([m(x) for m in _members_as_mlps(ens)])
    np.testing.assert_allclose(ens.member_values(x), solo, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(ens(x), solo.mean(axis=0), rtol=1e-5, atol=1e-6)
    assert ens(x).shape == (4, 9)


@pytest.mark.parametrize("per_member", [True, False])
def test_each_member_steps_exactly_as_it_would_alone(per_member):
    ens = EnsembleMLP(7, (6, 5), 3, np.random.default_rng(1))
    solo = _members_as_mlps(ens)
    rng = np.random.default_rng(3)
    for _ in range(3):  # momentum buffers too
        if per_member:
            x = rng.normal(size=(3, 10, 7)).astype(np.float32)
            y = rng.normal(size=(3, 10)).astype(np.float32)
        else:  # one shared batch (imitation)
            x = np.broadcast_to(rng.normal(size=(10, 7)).astype(np.float32), (3, 10, 7))
            y = np.broadcast_to(rng.normal(size=10).astype(np.float32), (3, 10))
        ens.sgd_mse_step(x if per_member else x[0], y if per_member else y[0], 0.05, 0.9)
        for k, m in enumerate(solo):
            m.sgd_mse_step(x[k], y[k], 0.05, 0.9)
    for k, m in enumerate(solo):
        for name, v in m.state_dict().items():
            np.testing.assert_allclose(ens.state_dict()[name][k], v, rtol=1e-5, atol=1e-6)


def test_a_member_count_below_one_is_refused():
    with pytest.raises(ValueError, match="at least one member"):
        EnsembleMLP(7, (6,), 0, np.random.default_rng(0))
