"""SARL's numpy value network: autograd-exact gradients, permutation invariance, any crowd size."""

import numpy as np
import pytest
import torch

from crowdplan.policies.attention_value import LAST_RELU, N_HUMAN, N_SELF, STACKS, AttentionValue, pad_value_rows
from crowdplan.policies.features import HUMAN_FEATURES


def _torch_value(net: AttentionValue, x: np.ndarray):
    """The same maths in torch, on copies of the numpy weights (leaf tensors, for autograd)."""
    params = [torch.tensor(p, requires_grad=True) for p in net.parameters()]
    it = iter(params)
    stacks = {k: [(next(it), next(it)) for _ in net.layers[k][0]] for k in STACKS}

    def run(k, h):
        for i, (w, b) in enumerate(stacks[k]):
            h = h @ w + b
            if i < len(stacks[k]) - 1 or LAST_RELU[k]:
                h = torch.relu(h)
        return h

    x = torch.tensor(x)
    b, n = x.shape[0], (x.shape[1] - N_SELF) // N_HUMAN
    robot, humans = x[:, :N_SELF], x[:, N_SELF:].reshape(b, n, N_HUMAN)
    e = run("embed", torch.cat([robot[:, None].expand(b, n, N_SELF), humans], -1))
    alpha = torch.softmax(run("score", torch.cat([e, e.mean(1, keepdim=True).expand_as(e)], -1))[..., 0], -1)
    pooled = (alpha[..., None] * run("feature", e)).sum(1)
    return run("value", torch.cat([robot, pooled], -1))[:, 0], params


def _batch(b=7, n=4, seed=0):
    x = np.random.default_rng(seed).normal(size=(b, N_SELF + N_HUMAN * n)).astype(np.float32)
    radius = x[:, N_SELF:].reshape(b, n, N_HUMAN)[..., HUMAN_FEATURES.index("radius")]
    np.abs(radius, out=radius)  # a negative radius is no one (next test)
    return x


def test_rows_of_no_one_change_neither_values_nor_gradients():
    """Rows of negative radius (absent from a replayed scene, or padding) are left out of the pooling."""
    net = AttentionValue(np.random.default_rng(5))
    x, y = _batch(b=6, n=3, seed=6), np.random.default_rng(7).normal(size=6).astype(np.float32)
    empty = np.zeros((6, 2, N_HUMAN), np.float32)
    empty[..., HUMAN_FEATURES.index("radius")] = -1.0
    empty[..., 0] = 0.5  # an absent pedestrian's position is wherever it waits
    padded = np.concatenate([x, empty.reshape(6, -1)], axis=1)
    np.testing.assert_allclose(net(padded), net(x), rtol=1e-5, atol=1e-6)
    loss, grads = net._mse_grads(x, y)
    loss_p, grads_p = net._mse_grads(padded, y)
    assert loss_p == pytest.approx(loss, rel=1e-5)
    for g, h in zip(grads, grads_p, strict=True):
        np.testing.assert_allclose(h, g, rtol=1e-4, atol=1e-6)
    nobody = padded.copy()
    nobody[:, N_SELF:].reshape(6, 5, N_HUMAN)[..., HUMAN_FEATURES.index("radius")] = -1.0
    none = net(x[:, :N_SELF])  # nobody there pools nothing, as an empty crowd
    np.testing.assert_allclose(net(nobody), none, rtol=1e-5, atol=1e-6)


def test_padding_adds_rows_of_no_one_to_a_common_width_and_refuses_a_ragged_one():
    net = AttentionValue(np.random.default_rng(5))
    x = _batch(b=4, n=2, seed=8)
    padded = pad_value_rows(x, N_SELF + 5 * N_HUMAN)
    assert padded.shape == (4, N_SELF + 5 * N_HUMAN) and pad_value_rows(x, x.shape[1]) is x
    np.testing.assert_array_equal(padded[:, : x.shape[1]], x)
    np.testing.assert_allclose(net(padded), net(x), rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="cannot pad value features"):
        pad_value_rows(x, x.shape[1] + 3)


def test_forward_and_gradients_match_autograd():
    net = AttentionValue(np.random.default_rng(1))
    x, y = _batch(), np.random.default_rng(2).normal(size=7).astype(np.float32)
    v_t, params = _torch_value(net, x)
    np.testing.assert_allclose(net(x), v_t.detach().numpy(), rtol=1e-5, atol=1e-6)
    loss_t = ((v_t - torch.tensor(y)) ** 2).mean()
    loss_t.backward()
    loss, grads = net._mse_grads(x, y)
    assert loss == pytest.approx(loss_t.item(), rel=1e-5)
    assert len(grads) == len(params)
    for g, p in zip(grads, params, strict=True):
        np.testing.assert_allclose(g, p.grad.numpy(), rtol=1e-4, atol=1e-6)


def test_sgd_step_matches_torch_sgd():
    net = AttentionValue(np.random.default_rng(3))
    x, y = _batch(seed=4), np.zeros(7, np.float32)
    v_t, params = _torch_value(net, x)
    opt = torch.optim.SGD(params, lr=0.01, momentum=0.9)
    ((v_t - torch.tensor(y)) ** 2).mean().backward()
    opt.step()
    net.sgd_mse_step(x, y, 0.01, 0.9)
    for p, q in zip(net.parameters(), params, strict=True):
        np.testing.assert_allclose(p, q.detach().numpy(), rtol=1e-5, atol=1e-7)


def test_any_crowd_size_and_human_order_does_not_matter():
    net = AttentionValue(np.random.default_rng(5))
    x = _batch(b=3, n=6, seed=6)
    humans = x[:, N_SELF:].reshape(3, 6, N_HUMAN)
    shuffled = np.concatenate([x[:, :N_SELF], humans[:, ::-1].reshape(3, -1)], 1)
    np.testing.assert_allclose(net(x), net(shuffled), rtol=1e-5, atol=1e-6)
    assert net.last_attention.shape == (3, 6)
    np.testing.assert_allclose(net.last_attention.sum(1), 1.0, rtol=1e-5)
    assert net(x[:, : N_SELF + 2 * N_HUMAN]).shape == (3,)
    assert net(x[:, :N_SELF]).shape == (3,)  # no humans: the pooled feature is zero
    loss, grads = net._mse_grads(x[:, :N_SELF], np.zeros(3, np.float32))
    assert np.isfinite(loss) and len(grads) == len(net.parameters())
    assert net(np.stack([x, x])).shape == (2, 3)  # leading dims, as DVL's (B, K) candidates


def test_state_dict_round_trip_and_copy():
    a, b = AttentionValue(np.random.default_rng(7)), AttentionValue(np.random.default_rng(8))
    x = _batch(seed=9)
    assert not np.allclose(a(x), b(x))
    b.load_state_dict(a.state_dict())
    np.testing.assert_array_equal(a(x), b(x))
    c = AttentionValue(np.random.default_rng(10))
    c.copy_from(a)
    np.testing.assert_array_equal(a(x), c(x))
    with pytest.raises(KeyError):
        AttentionValue(np.random.default_rng(0), embed_sizes=(10, 20)).load_state_dict(a.state_dict())
