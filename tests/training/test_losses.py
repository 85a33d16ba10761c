import numpy as np
import pytest
import torch

from crowdplan.training.losses import a2cmp_losses, discounted_returns, td_targets


def test_discounted_returns_hand_computed():
    # G2 = 1, G1 = 0 + 0.5 * 1 = 0.5, G0 = -0.1 + 0.5 * 0.5 = 0.15
    np.testing.assert_allclose(discounted_returns(np.array([-0.1, 0.0, 1.0]), 0.5), [0.15, 0.5, 1.0])


def test_td_targets_stop_at_terminal():
    y = td_targets(np.array([0.0, 1.0]), np.array([2.0, 5.0]), np.array([0.0, 1.0]), np.array([0.9, 0.9]))
    np.testing.assert_allclose(y, [1.8, 1.0])


def test_a2cmp_losses_hand_computed():
    # Two actions with equal logits: pi = (0.5, 0.5), log pi = -ln 2, H = ln 2.
    logits = torch.zeros(2, 2, requires_grad=True)
    values = torch.tensor([0.2, -0.1], requires_grad=True)
    actions = torch.tensor([0, 1])
    targets = torch.tensor([1.0, -0.5])
    out = a2cmp_losses(logits, values, actions, targets, entropy_coef=0.01, critic_coef=0.5)
    adv = np.array([0.8, -0.4])
    ln2 = np.log(2.0)
    policy = -np.mean(-ln2 * adv) - 0.01 * ln2
    critic = np.mean(adv**2)
    assert out["policy"].item() == pytest.approx(policy, rel=1e-6)
    assert out["critic"].item() == pytest.approx(critic, rel=1e-6)
    assert out["total"].item() == pytest.approx(policy + 0.5 * critic, rel=1e-6)
    assert out["entropy"].item() == pytest.approx(ln2, rel=1e-6)


def test_advantage_is_not_differentiated_through_the_policy_term():
    logits = torch.zeros(1, 3, requires_grad=True)
    values = torch.tensor([0.0], requires_grad=True)
    out = a2cmp_losses(logits, values, torch.tensor([1]), torch.tensor([1.0]), entropy_coef=0.0, critic_coef=0.0)
    out["total"].backward()
    assert values.grad is None or float(values.grad.abs().sum()) == 0.0  # only the critic term moves V
    # d/dlogits of -log softmax_1 * A with A = 1: softmax - onehot = (1/3, -2/3, 1/3)
    np.testing.assert_allclose(logits.grad.numpy()[0], [1 / 3, -2 / 3, 1 / 3], rtol=1e-6)
