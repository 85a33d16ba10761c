"""training/common.py: flush-to-zero around the SGD steps."""

import numpy as np

from crowdplan.config import load_config
from crowdplan.policies.ensemble_value import EnsembleMLP
from crowdplan.policies.mlp import MLP
from crowdplan.training.common import flushing_denormals
from crowdplan.training.dvl import DVLTrainer
from crowdplan.training.imitation import imitate_value

SUB = np.float32(6e-45)  # where a dead unit's momentum settles: 4 * 2**-149 times 0.9 rounds back to it


def _flushed() -> bool:
    return bool(np.float32(1e-40) * np.float32(1.0) == 0.0)


def test_flushing_denormals_zeroes_subnormals_inside_the_block_only():
    assert not _flushed()
    assert np.float32(SUB) * np.float32(0.9) == SUB  # the fixed point the docstring names
    with flushing_denormals():
        assert _flushed()
    assert not _flushed()


def _with_subnormal_momentum(net, rng):
    """Four first-layer units off for every row (zero gradients), every momentum entry subnormal."""
    net.biases[0][..., :4] = -1e3
    x = rng.normal(size=(64, net.input_dim)).astype(np.float32)
    net.sgd_mse_step(x, rng.normal(size=64).astype(np.float32), 1e-3, 0.9)
    for buf in net._momentum:
        buf[...] = SUB
    buf.reshape(-1)[::3] = np.float32(1e-39)
    return x


def test_a_step_under_flushing_gives_the_same_weights_and_drops_the_subnormal_momentum():
    for make in (lambda r: MLP(13, (32, 16), r), lambda r: EnsembleMLP(13, (32, 16), 3, r)):
        a, b = make(np.random.default_rng(0)), make(np.random.default_rng(0))
        rng = np.random.default_rng(1)
        x = _with_subnormal_momentum(a, rng)
        _with_subnormal_momentum(b, np.random.default_rng(1))
        y = rng.normal(size=64).astype(np.float32)
        a.sgd_mse_step(x, y, 1e-3, 0.9)
        with flushing_denormals():
            b.sgd_mse_step(x, y, 1e-3, 0.9)
        for p, q in zip(a.parameters(), b.parameters(), strict=True):
            np.testing.assert_array_equal(p, q)
        tiny = [(m != 0) & (np.abs(m) < np.finfo(np.float32).tiny) for m in (*a._momentum, *b._momentum)]
        n = len(a._momentum)
        assert sum(t.sum() for t in tiny[:n]) > 0 and sum(t.sum() for t in tiny[n:]) == 0


def test_dvl_minibatch_steps_and_value_imitation_run_flushed_and_leave_the_flags_off(tmp_path, monkeypatch):
    import crowdplan.policies.mlp as mlp_module

    seen = []
    original = mlp_module.NumpyRegressor.sgd_mse_step

    def spy(self, *args):
        seen.append(_flushed())
        return original(self, *args)

    monkeypatch.setattr(mlp_module.NumpyRegressor, "sgd_mse_step", spy)
    cfg = load_config(overrides=["dvl.il_episodes=4", "dvl.il_epochs=1", "dvl.rl_episodes=1", "dvl.validation_cases=0"])
    trainer = DVLTrainer(cfg, tmp_path / "run", progress=False)
    trainer.imitation()
    n_il = len(seen)
    trainer.optimise(3)
    assert n_il > 0 and len(seen) == n_il + 3 and all(seen)
    assert not _flushed()
    rng = np.random.default_rng(0)
    data = {"state": rng.normal(size=(20, 13)).astype(np.float32), "value": np.zeros(20, np.float32)}
    imitate_value(MLP(13, (8,), rng), data, 1, 0.01, 0.9, 10, rng)
    assert all(seen) and not _flushed()
