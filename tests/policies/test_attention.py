import numpy as np
import torch

from crowdplan import types as T
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.a2cmp import A2CMPPolicy
from crowdplan.policies.attention import AttentionActorCritic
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
        logits, value = net(torch.randn(4, T.ROBOT_DIM + T.HUMAN_DIM * n))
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
