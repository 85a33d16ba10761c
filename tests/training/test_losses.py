import numpy as np
import pytest
import torch

from crowdplan.training.losses import a2cmp_losses, discounted_returns, lambda_returns, td_targets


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


def test_ratio_loss_matches_eq25_gradient_on_fresh_data_and_is_bounded():
    torch.manual_seed(0)
    logits = torch.randn(6, 5)
    actions = torch.tensor([0, 1, 2, 3, 4, 0])
    targets, values = torch.randn(6), torch.randn(6)
    mu = torch.softmax(logits, -1).gather(-1, actions[:, None]).squeeze(-1)  # data from the current policy
    grads = []
    for behaviour in (None, mu):
        lg = logits.clone().requires_grad_(True)
        out = a2cmp_losses(lg, values, actions, targets, 0.0, 0.0, behaviour_probs=behaviour, ratio_clip=2.0)
        out["policy"].backward()
        grads.append(lg.grad)
    torch.testing.assert_close(grads[0], grads[1])
    # Negative advantage on a stale action: the log loss is unbounded below, the ratio loss is not.
    lg = torch.tensor([[-30.0, 0.0]])
    stale = dict(values=torch.tensor([0.0]), actions=torch.tensor([0]), targets=torch.tensor([-1.0]))
    log_loss = a2cmp_losses(lg, stale["values"], stale["actions"], stale["targets"], 0.0, 0.0)["policy"]
    ratio_loss = a2cmp_losses(
        lg, stale["values"], stale["actions"], stale["targets"], 0.0, 0.0, behaviour_probs=torch.tensor([0.5])
    )["policy"]
    assert log_loss.item() < -29.0
    assert 0.0 <= ratio_loss.item() < 1e-12


def test_normalized_advantage_has_zero_mean_unit_std_in_the_policy_term():
    logits = torch.zeros(4, 2)  # log pi = -ln 2 everywhere
    actions = torch.tensor([0, 1, 0, 1])
    targets = torch.tensor([1.0, 2.0, 3.0, 4.0])
    out = a2cmp_losses(logits, torch.zeros(4), actions, targets, 0.0, 0.0, normalize_advantage=True)
    # mean(-log pi * A_hat) with mean(A_hat) = 0 is 0; the critic still sees the raw advantage
    assert abs(out["policy"].item()) < 1e-6
    assert out["critic"].item() == pytest.approx(np.mean([1.0, 4.0, 9.0, 16.0]))


def test_external_advantage_stats_normalise_a_single_experience():
    # One experience with A = 0.5 - 0.1 = 0.4, normalised by minibatch stats (0.2, 0.1): A' = 2.
    logits = torch.zeros(1, 4, requires_grad=True)
    out = a2cmp_losses(
        logits,
        torch.tensor([0.1]),
        torch.tensor([2]),
        torch.tensor([0.5]),
        entropy_coef=0.0,
        critic_coef=0.5,
        normalize_advantage=True,
        advantage_stats=(0.2, 0.1),
    )
    assert abs(out["advantage"].item() - 2.0) < 1e-5
    assert abs(out["policy"].item() - (-np.log(0.25) * 2.0)) < 1e-5
    assert abs(out["critic"].item() - 0.16) < 1e-6


def test_lambda_returns_span_one_step_td_to_monte_carlo():
    r = np.array([0.0, -0.01, 1.0])
    v_next = np.array([0.5, 0.6, 7.0])  # the last is past the terminal and must be ignored
    done = np.array([0.0, 0.0, 1.0])
    g = np.array([0.9, 0.9, 0.9])
    np.testing.assert_allclose(lambda_returns(r, v_next, done, g, 0.0), td_targets(r, v_next, done, g))
    np.testing.assert_allclose(lambda_returns(r, v_next, done, g, 1.0), [0.9 * (-0.01 + 0.9), -0.01 + 0.9, 1.0])
    # lam = 0.5: G2 = 1; G1 = -0.01 + 0.9 (0.5 0.6 + 0.5 1) = 0.71; G0 = 0.9 (0.5 0.5 + 0.5 0.71) = 0.5445
    np.testing.assert_allclose(lambda_returns(r, v_next, done, g, 0.5), [0.5445, 0.71, 1.0])


def test_lambda_returns_of_a_truncated_episode_bootstrap_from_its_last_next_value():
    r = np.array([0.0, 0.5])
    v_next = np.array([2.0, 3.0])  # V'(s_2) = 3: the episode stopped there, not at a terminal
    done = np.array([0.0, 0.0])
    g = np.array([0.9, 0.9])
    # lam = 1: G1 = 0.5 + 0.9 * 3 = 3.2; G0 = 0.9 * 3.2 = 2.88
    np.testing.assert_allclose(lambda_returns(r, v_next, done, g, 1.0), [2.88, 3.2])
    np.testing.assert_allclose(lambda_returns(r, v_next, done, g, 0.0), td_targets(r, v_next, done, g))
