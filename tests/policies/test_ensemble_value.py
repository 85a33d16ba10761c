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


def _sgd_run(threads: int) -> tuple[EnsembleMLP, list[float], np.ndarray]:
    ens = EnsembleMLP(11, (40, 30), 3, np.random.default_rng(5))
    ens.threads = threads
    rng = np.random.default_rng(6)
    losses = []
    for _ in range(5):
        x = rng.normal(size=(3, 64, 11)).astype(np.float32)
        losses.append(ens.sgd_mse_step(x, rng.normal(size=(3, 64)), 0.01, 0.9))
    probe = rng.normal(size=(81, 11)).astype(np.float32)
    return ens, losses, ens.member_values(probe)


@pytest.mark.parametrize("threads", [2, 3, 8])
def test_members_in_threads_give_bit_identical_steps_losses_and_values(threads):
    one, losses_one, values_one = _sgd_run(1)
    many, losses_many, values_many = _sgd_run(threads)
    assert losses_many == losses_one
    assert np.array_equal(values_many, values_one)
    for p, q in zip(many.parameters(), one.parameters(), strict=True):
        assert np.array_equal(p, q)
    for p, q in zip(many._momentum, one._momentum, strict=True):
        assert np.array_equal(p, q)


def test_dvl_member_threads_reaches_the_trainer_networks(tmp_path):
    from crowdplan.config import load_config
    from crowdplan.training.dvl import DVLTrainer

    over = ["dvl.il_episodes=2", "dvl.il_epochs=1", "dvl.rl_episodes=1", "dvl.validation_cases=0"]
    tr = DVLTrainer(load_config(overrides=[*over, "dvl.member_threads=2"]), tmp_path / "run", progress=False)
    assert tr.model.threads == 2 and tr.target.threads == 2
    assert DVLTrainer(load_config(overrides=over), tmp_path / "run1", progress=False).model.threads == 1


def test_members_run_in_pool_threads_only_when_asked():
    import threading

    ens = EnsembleMLP(4, (3,), 3, np.random.default_rng(0))
    names = lambda: set(ens._each_member(lambda m: threading.current_thread().name))  # noqa: E731
    assert names() == {threading.current_thread().name}
    ens.threads = 2
    assert all(n.startswith("crowdplan-ensemble") for n in names())


def test_a_forked_child_gets_its_own_member_threads():
    import multiprocessing as mp

    ens = EnsembleMLP(4, (3,), 3, np.random.default_rng(0))
    ens.threads = 2
    want = ens.member_values(np.ones((2, 4), np.float32))  # the parent's pool now exists
    ctx = mp.get_context("fork")
    with ctx.Pool(1) as pool:
        got = pool.apply_async(ens.member_values, (np.ones((2, 4), np.float32),)).get(timeout=60)
    assert np.array_equal(got, want)
