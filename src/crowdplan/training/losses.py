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


def a2cmp_losses(
    logits: torch.Tensor,
    values: torch.Tensor,
    actions: torch.Tensor,
    targets: torch.Tensor,
    entropy_coef: float,
    critic_coef: float,
) -> dict[str, torch.Tensor]:
    """Eqs. 21-26 on a minibatch.

    A = V(s) - V'(s) with V(s) the stored target (Eq. 21); critic loss A^2 (Eq. 22);
    policy loss -log pi(a|s) A - beta H(pi(s)) with A held constant (Eq. 23-25,
    as a loss to minimise); total L_pi + lambda L_v (Eq. 26). All are means over
    the minibatch.
    """
    advantage = targets - values
    log_probs = F.log_softmax(logits, dim=-1)
    entropy = -(log_probs.exp() * log_probs).sum(-1)
    chosen = log_probs.gather(-1, actions.long().unsqueeze(-1)).squeeze(-1)
    policy_loss = -(chosen * advantage.detach()).mean() - entropy_coef * entropy.mean()
    critic_loss = advantage.pow(2).mean()
    return {
        "total": policy_loss + critic_coef * critic_loss,
        "policy": policy_loss,
        "critic": critic_loss,
        "entropy": entropy.mean(),
        "advantage": advantage.detach().mean(),
    }
