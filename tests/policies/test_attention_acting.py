"""SARL's acting forward: the training forward's values and attention, in blocks, per thread."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from crowdplan.policies import attention_acting
from crowdplan.policies.attention_value import N_HUMAN, N_SELF, AttentionValue
from crowdplan.policies.features import HUMAN_FEATURES


def _batch(b, n, seed):
    x = np.random.default_rng(seed).normal(size=(b, N_SELF + N_HUMAN * n)).astype(np.float32)
    radius = x[:, N_SELF:].reshape(b, n, N_HUMAN)[..., HUMAN_FEATURES.index("radius")]
    np.abs(radius, out=radius)  # a negative radius is no one
    return x


@pytest.mark.parametrize("n, absent", [(4, 0), (6, 2), (3, 3), (0, 0)])
def test_the_acting_forward_has_the_training_forwards_values_and_attention(n, absent):
    """Acting regroups the sums (policies/attention_acting.py); values agree to float32 rounding."""
    net = AttentionValue(np.random.default_rng(11))
    x = _batch(b=40, n=n, seed=12)
    if absent:  # the last rows of each state are no one
        x[:, N_SELF:].reshape(40, n, N_HUMAN)[:, n - absent :, HUMAN_FEATURES.index("radius")] = -1.0
    want, cache = net._forward(x)
    got = net(x)
    assert got.dtype == np.float32 and got.shape == (40,)
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)
    if n:
        np.testing.assert_allclose(net.last_attention, cache["alpha"], rtol=1e-5, atol=1e-7)
    assert net.last_attention.shape == (40, n)


def test_acting_in_blocks_gives_the_values_of_one_block(monkeypatch):
    """A large batch runs in blocks of PAIR_ROWS pair rows; the cut changes no value beyond rounding."""
    net = AttentionValue(np.random.default_rng(13))
    x = _batch(b=37, n=5, seed=14)
    whole, alpha = net(x), net.last_attention.copy()
    monkeypatch.setattr(attention_acting, "PAIR_ROWS", 12)  # 2 states a block: 19 blocks, the last of 1
    np.testing.assert_allclose(net(x), whole, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(net.last_attention, alpha, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(net(x[:, :N_SELF]), net._forward(x[:, :N_SELF])[0], rtol=1e-5, atol=1e-6)


def test_threads_acting_at_once_do_not_share_buffers():
    """The acting buffers are per thread: concurrent calls return what serial calls return."""
    net = AttentionValue(np.random.default_rng(15))
    inputs = [_batch(b=30 + 7 * i, n=2 + i, seed=20 + i) for i in range(4)]
    serial = [net(x) for x in inputs]
    with ThreadPoolExecutor(4) as pool:
        for _ in range(5):
            parallel = list(pool.map(net, inputs * 3))
            for got, want in zip(parallel, serial * 3, strict=True):
                np.testing.assert_array_equal(got, want)
