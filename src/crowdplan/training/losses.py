"""The maths of the trainers as small pure functions (tested on hand-computed numbers)."""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F


def discounted_returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """G_t = sum_{k >= t} gamma^(k - t) r_k: the value targets of imitation learning."""
    out = np.zeros(len(rewards))
    acc = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        acc = rewards[t] + gamma * acc
        out[t] = acc
    return out


def td_targets(rewards, next_values, dones, discounts):
    """r + gamma (1 - done) V'(s'): Eq. 19 read at the next state, and 0 after a terminal state."""
    return rewards + discounts * next_values * (1.0 - dones)


def lambda_returns(rewards, next_values, dones, discounts, lam: float) -> np.ndarray:
    """TD(lambda) targets of one episode: G_t = r_t + g_t ((1 - lam) V'(s_{t+1}) + lam G_{t+1}), 0 past a terminal.

    ``lam = 0`` is Eq. 19 (read at the next state), i.e. :func:`td_targets`; ``lam = 1`` is
    the Monte-Carlo return of a finished episode; a truncated one bootstraps from its last
    next value. Arrays are (T,), in time order.
    """
    out = np.zeros(len(rewards))
    # An episode cut short (a timeout: not terminal at its end) continues from V'(s_T).
    acc = float(next_values[-1]) if len(rewards) and not dones[-1] else 0.0
    for t in range(len(rewards) - 1, -1, -1):
        live = 1.0 - float(dones[t])
        acc = rewards[t] + discounts[t] * live * ((1.0 - lam) * next_values[t] + lam * acc)
        out[t] = acc
    return out


def a2cmp_losses(
    logits: torch.Tensor,
    values: torch.Tensor,
    actions: torch.Tensor,
    targets: torch.Tensor,
    entropy_coef: float,
    critic_coef: float,
    behaviour_probs: torch.Tensor | None = None,
    ratio_clip: float = 1.0,
    normalize_advantage: bool = False,
    advantage_stats: tuple[float, float] | None = None,
) -> dict[str, torch.Tensor]:
    """Eqs. 21-26 on a minibatch drawn from the replay memory.

    A = V(s) - V'(s) with V(s) the stored target (Eq. 21); critic loss A^2 (Eq. 22);
    total L_pi + lambda L_v (Eq. 26); means over the minibatch.

    Policy term. Without ``behaviour_probs`` it is Eq. 25 literally,
    ``-log pi(a|s) A - beta H``. Replayed actions come from older policies, and
    for them that loss is unbounded: it can drive pi(a|s) of every replayed
    action with A < 0 to zero, which collapses the policy. With
    ``behaviour_probs`` mu(a|s) (the probability the acting network gave the
    action) the term is Eq. 23's objective pi(a|s) A, taken relative to mu:
    ``-min(pi/mu, ratio_clip) A - beta H``. Its gradient at pi = mu is exactly
    Eq. 25's, and it is bounded, since the ratio cannot fall below 0 and stops
    pushing once it exceeds ``ratio_clip``.

    ``advantage_stats`` (mean, std) normalise with statistics taken elsewhere, e.g. over
    the whole minibatch when its experiences are applied one at a time.
    """
    advantage = targets - values
    log_probs = F.log_softmax(logits, dim=-1)
    entropy = -(log_probs.exp() * log_probs).sum(-1)
    chosen = log_probs.gather(-1, actions.long().unsqueeze(-1)).squeeze(-1)
    adv = advantage.detach()
    if normalize_advantage and advantage_stats is not None:
        adv = (adv - advantage_stats[0]) / (advantage_stats[1] + 1e-8)
    elif normalize_advantage and adv.numel() > 1:
        # A common A2C/PPO practice (not in the paper): removes the bias of a miscalibrated critic.
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    if behaviour_probs is None:
        surrogate = chosen * adv
    else:
        ratio = torch.exp(chosen - torch.log(behaviour_probs.clamp_min(1e-8)))
        surrogate = torch.clamp(ratio, max=ratio_clip) * adv
    policy_loss = -surrogate.mean() - entropy_coef * entropy.mean()
    critic_loss = advantage.pow(2).mean()
    return {
        "total": policy_loss + critic_coef * critic_loss,
        "policy": policy_loss,
        "critic": critic_loss,
        "entropy": entropy.mean(),
        "advantage": adv.mean(),
    }
