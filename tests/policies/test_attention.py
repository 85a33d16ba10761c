import numpy as np
import pytest
import torch

from crowdplan import types as T
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.a2cmp import A2CMPPolicy
from crowdplan.policies.attention import AttentionActorCritic, pad_entities
from crowdplan.policies.base import Observation
from crowdplan.policies.networks import build_network


def _obs(n, rng):
    robot = np.zeros((2, T.ROBOT_DIM))
    robot[:, [T.R_RADIUS, T.R_VPREF]] = [0.3, 1.0]
    robot[:, [T.R_GX, T.R_GY]] = [[4.0, 0.0], [0.0, 4.0]]
    humans = np.zeros((2, n, T.HUMAN_DIM))
    humans[..., : T.H_VY + 1] = rng.normal(size=(2, n, 4)) * 2
    humans[..., T.H_RADIUS] = 0.3
    return Observation(robot, humans, 0.25)


def test_one_network_serves_every_crowd_size():
    torch.manual_seed(0)
    net = AttentionActorCritic()
    for n in (0, 1, 5, 20):
        x = torch.randn(4, T.ROBOT_DIM + T.HUMAN_DIM * n)
        x[:, T.ROBOT_DIM + T.H_RADIUS :: T.HUMAN_DIM] = x[:, T.ROBOT_DIM + T.H_RADIUS :: T.HUMAN_DIM].abs()  # real
        logits, value = net(x)
        assert logits.shape == (4, 81) and value.shape == (4,)
        assert net.last_attention.shape == (4, n)
        if n:
            torch.testing.assert_close(net.last_attention.sum(-1), torch.ones(4))


def test_pooling_ignores_the_order_of_the_humans():
    torch.manual_seed(1)
    net = AttentionActorCritic()
    robot = torch.randn(3, T.ROBOT_DIM)
    humans = torch.randn(3, 6, T.HUMAN_DIM)
    a = net(torch.cat([robot, humans.reshape(3, -1)], dim=1))
    b = net(torch.cat([robot, humans[:, torch.randperm(6)].reshape(3, -1)], dim=1))
    torch.testing.assert_close(a[0], b[0])
    torch.testing.assert_close(a[1], b[1])


def test_policy_acts_for_any_crowd_and_records_attention_per_human():
    torch.manual_seed(2)
    rng = np.random.default_rng(0)
    pol = A2CMPPolicy(build_network("attention", 0, 81, (128, 256)), ActionSet()).freeze()  # freeze: a no-op here
    for n in (3, 12):
        obs = _obs(n, rng)
        out = pol.act(obs, rng)
        assert out.velocities.shape == (2, 2)
        att = out.extras["attention"]
        assert att.shape == (2, n)
        np.testing.assert_allclose(att.sum(axis=1), 1.0, atol=1e-6)
    # the weights follow the humans, not the nearest-first order the network reads
    obs = _obs(4, rng)
    flipped = Observation(obs.robot, obs.humans[:, ::-1].copy(), obs.time_step_s)
    att, att_flipped = pol.act(obs, rng).extras["attention"], pol.act(flipped, rng).extras["attention"]
    np.testing.assert_allclose(att_flipped, att[:, ::-1], atol=1e-6)


def test_frozen_numpy_attention_matches_torch():
    torch.manual_seed(3)
    rng = np.random.default_rng(1)
    net = build_network("attention", 0, 81, (128, 256))
    live = A2CMPPolicy(net, ActionSet())
    frozen = A2CMPPolicy(net, ActionSet()).freeze()
    for n in (0, 3, 12):
        obs = _obs(n, rng)
        p_live, v_live = live.distribution(obs)
        att_live = live.attention(obs)
        p_frozen, v_frozen = frozen.distribution(obs)
        np.testing.assert_allclose(p_frozen, p_live, atol=1e-5)
        np.testing.assert_allclose(v_frozen, v_live, atol=1e-5)
        if n:
            np.testing.assert_allclose(frozen.attention(obs), att_live, atol=1e-6)


def test_padding_rows_change_nothing_in_torch_and_numpy():
    """A state padded to a wider minibatch (mixed crowd sizes) gives the unpadded state's outputs."""
    torch.manual_seed(4)
    net = AttentionActorCritic()
    fn = net.numpy_forward()
    rng = np.random.default_rng(2)
    for n in (1, 4):
        x = rng.normal(size=(3, T.ROBOT_DIM + T.HUMAN_DIM * n)).astype(np.float32)
        x[:, T.ROBOT_DIM + T.H_RADIUS :: T.HUMAN_DIM] = 0.3
        wide = pad_entities(x, T.ROBOT_DIM + T.HUMAN_DIM * (n + 5))
        assert wide.shape == (3, T.ROBOT_DIM + T.HUMAN_DIM * (n + 5))
        with torch.no_grad():
            a, b = net(torch.from_numpy(x)), net(torch.from_numpy(wide))
        torch.testing.assert_close(b[0], a[0])
        torch.testing.assert_close(b[1], a[1])
        assert torch.all(net.last_attention[:, n:] == 0)
        la, va, _ = fn(x)
        lb, vb, alpha = fn(wide)
        np.testing.assert_allclose(lb, la, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(vb, va, rtol=1e-5, atol=1e-5)
        assert np.all(alpha[:, n:] == 0)
    # a state of padding only pools nothing, as a crowd of none does
    empty = pad_entities(np.zeros((2, T.ROBOT_DIM), np.float32), T.ROBOT_DIM + T.HUMAN_DIM * 3)
    with torch.no_grad():
        logits, value = net(torch.from_numpy(empty))
        logits0, value0 = net(torch.zeros(2, T.ROBOT_DIM))
    torch.testing.assert_close(logits, logits0)
    assert np.all(np.isfinite(fn(empty)[0]))


def test_pad_entities_refuses_a_width_that_is_not_whole_rows():
    with pytest.raises(ValueError, match="cannot pad"):
        pad_entities(np.zeros((1, T.ROBOT_DIM + 5)), T.ROBOT_DIM + 7)
