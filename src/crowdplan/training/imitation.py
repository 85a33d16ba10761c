"""Demonstrations and imitation learning (Algorithm 1 line 1, Algorithm 3 lines 1-2)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
import torch.nn.functional as F

from crowdplan.config import Config
from crowdplan.envs.rewards import step_discount
from crowdplan.policies.base import Policy
from crowdplan.rollout import Case, EpisodeRecord, run_episodes
from crowdplan.training.common import qualified
from crowdplan.training.losses import discounted_returns
from crowdplan.types import R_VPREF


def collect_demonstrations(
    cfg: Config, policy: Policy, n_episodes: int, seed: int, rng: np.random.Generator, batch_size: int = 16, bar=None
) -> list[EpisodeRecord]:
    """Run a demonstrator on training cases; keep qualified episodes (goal or collision)."""
    cases = [Case("train", i, seed) for i in range(n_episodes)]
    recs = run_episodes(
        cfg, policy, cases, rng, batch_size=batch_size, on_episode=(lambda _r: bar.update(1)) if bar else None
    )
    return [r for r in recs if qualified(r)]


def demonstration_arrays(
    recs: list[EpisodeRecord], encode: Callable, cfg: Config, label: Callable | None = None
) -> dict[str, np.ndarray]:
    """States, action labels and discounted-return value targets of the demonstrations.

    ``label(velocities, robot_states)`` maps the teacher's world-frame velocities to the
    student's action labels; without it the teacher's own action indices are used.
    """
    states, actions, values = [], [], []
    for r in recs:
        gamma = float(step_discount(cfg.reward, r.time_step_s, r.robot[0, R_VPREF]))
        states.append(encode(r.robot[:-1], r.humans[:-1]))
        actions.append(label(r.velocities, r.robot[:-1]) if label is not None else r.action_index)
        values.append(discounted_returns(r.rewards, gamma))
    return {
        "state": np.concatenate(states).astype(np.float32),
        "action": np.concatenate(actions).astype(np.int64),
        "value": np.concatenate(values).astype(np.float32),
    }


def _batches(n: int, batch_size: int, rng: np.random.Generator):
    order = rng.permutation(n)
    for i in range(0, n, batch_size):
        yield order[i : i + batch_size]


def imitate_value(
    net, data: dict[str, np.ndarray], epochs: int, lr: float, momentum: float, batch_size: int, rng: np.random.Generator
) -> list[float]:
    """Regress V(s) on discounted returns (MSE, SGD with momentum as CrowdNav). Returns per-epoch losses.

    ``net`` is a :class:`crowdplan.policies.mlp.MLP`; its optimiser state is reset afterwards so
    reinforcement learning starts a fresh SGD, as CrowdNav does.
    """
    x, y = data["state"], data["value"]
    losses = []
    net.reset_optimizer()
    for _ in range(epochs):
        total = 0.0
        for idx in _batches(len(x), batch_size, rng):
            total += net.sgd_mse_step(x[idx], y[idx], lr, momentum) * len(idx)
        losses.append(total / max(len(x), 1))
    net.reset_optimizer()
    return losses


def imitate_actor_critic(
    net,
    optimizer: str,
    data: dict[str, np.ndarray],
    epochs: int,
    lr: float,
    batch_size: int,
    critic_coef: float,
    rng: np.random.Generator,
) -> list[dict]:
    """Actor learns the demonstrator's action labels (cross-entropy), critic learns discounted returns (MSE)."""
    if optimizer == "adam":
        opt = torch.optim.Adam(net.parameters(), lr=lr)
    else:
        opt = torch.optim.SGD(net.parameters(), lr=lr, momentum=0.9)
    x = torch.from_numpy(data["state"])
    a = torch.from_numpy(data["action"])
    y = torch.from_numpy(data["value"])
    history = []
    for _ in range(epochs):
        ce_sum = mse_sum = correct = 0.0
        for idx in _batches(len(x), batch_size, rng):
            logits, v = net(x[idx])
            ce = F.cross_entropy(logits, a[idx])
            mse = F.mse_loss(v, y[idx])
            loss = ce + critic_coef * mse
            opt.zero_grad()
            loss.backward()
            opt.step()
            ce_sum += ce.item() * len(idx)
            mse_sum += mse.item() * len(idx)
            correct += (logits.argmax(-1) == a[idx]).sum().item()
        n = max(len(x), 1)
        history.append({"cross_entropy": ce_sum / n, "critic_mse": mse_sum / n, "accuracy": correct / n})
    return history
