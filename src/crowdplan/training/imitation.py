"""Demonstrations and imitation learning (Algorithm 1 line 1, Algorithm 3 lines 1-2)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
import torch.nn.functional as F

from crowdplan.config import Config
from crowdplan.envs.rewards import step_discount
from crowdplan.parallel_rollout import run_chunks
from crowdplan.policies.base import Observation, Policy
from crowdplan.policies.orca import OrcaPolicy
from crowdplan.rollout import Case, EpisodeRecord, run_episodes
from crowdplan.training.common import flushing_denormals, progress_bar, qualified, stream_seed
from crowdplan.training.experience_updates import supported
from crowdplan.training.imitation_steps import ImitationSteps
from crowdplan.training.losses import discounted_returns
from crowdplan.types import R_VPREF


def collect_demonstrations(
    cfg: Config,
    policy: Policy,
    n_episodes: int,
    seed: int,
    rng: np.random.Generator,
    batch_size: int = 16,
    bar=None,
    workers: int = 1,
) -> list[EpisodeRecord]:
    """Run a demonstrator on training cases; keep qualified episodes (goal or collision).

    When none qualifies (a barely trained teacher that times out everywhere, as after the
    quick budgets) the timed-out episodes are kept instead: the student still learns the
    teacher's choices, and its critic the returns those choices earned until the time
    limit. :func:`only_timeouts` tells the caller, which records it in the run.

    The cases run in fixed chunks of ``batch_size``, each to its end, so a chunk's records
    do not depend on which process runs it: ``workers > 1`` spreads the chunks over that
    many processes and returns the same records. The teachers (DVL, ORCA) decide
    deterministically; a worker's ``rng`` is its own, so a teacher that drew from it would
    not be reproduced.
    """
    cases = [Case("train", i, seed) for i in range(n_episodes)]
    chunks = [cases[i : i + batch_size] for i in range(0, len(cases), batch_size)]
    recs: list[EpisodeRecord] = []
    if workers > 1 and len(chunks) > 1:
        recs = run_chunks(cfg, policy, chunks, workers, on_chunk=(lambda part: bar.update(len(part))) if bar else None)
    else:
        for chunk in chunks:
            recs += run_episodes(
                cfg, policy, chunk, rng, batch_size=batch_size, on_episode=(lambda _r: bar.update(1)) if bar else None
            )
    kept = [r for r in recs if qualified(r)]
    return kept or recs


def only_timeouts(recs: list[EpisodeRecord]) -> bool:
    """True when :func:`collect_demonstrations` fell back to timed-out episodes."""
    return bool(recs) and not any(qualified(r) for r in recs)


def demonstration_arrays(
    recs: list[EpisodeRecord],
    encode: Callable,
    cfg: Config,
    label: Callable | None = None,
    action_values: Callable | None = None,
) -> dict[str, np.ndarray]:
    """States, action labels and discounted-return value targets of the demonstrations.

    ``label(velocities, robot_states)`` maps the teacher's world-frame velocities to the
    student's action labels; without it the teacher's own action indices are used.
    ``action_values(observation)`` (a value-based teacher's Q over the student's labels)
    adds each state's ``regret``: max_a Q - Q(a), shape (T, K). The Q a teacher recorded
    while it acted (``extras["action_values"]``, which a DVL keeps) is used where present:
    it is the same function of the same states, so computing it again would double the
    teacher's arithmetic, the larger half of the demonstrations' cost.
    """
    states, actions, values, regrets = [], [], [], []
    for r in recs:
        gamma = float(step_discount(cfg.reward, r.time_step_s, r.robot[0, R_VPREF]))
        states.append(encode(r.robot[:-1], r.humans[:-1]))
        actions.append(label(r.velocities, r.robot[:-1]) if label is not None else r.action_index)
        values.append(discounted_returns(r.rewards, gamma))
        if action_values is not None:
            q = r.extras.get("action_values")
            if q is None:
                q = action_values(Observation(r.robot[:-1], r.humans[:-1], r.time_step_s))
            regrets.append(q.max(axis=1, keepdims=True) - q)
    out: dict[str, np.ndarray] = {
        "state": np.concatenate(states).astype(np.float32),
        "action": np.concatenate(actions).astype(np.int64),
        "value": np.concatenate(values).astype(np.float32),
    }
    if action_values is not None:
        out["regret"] = np.concatenate(regrets).astype(np.float32)
    return out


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
            with flushing_denormals():  # see crowdplan.training.common
                total += net.sgd_mse_step(x[idx], y[idx], lr, momentum) * len(idx)
        losses.append(total / max(len(x), 1))
    net.reset_optimizer()
    return losses


def imitate_actor_critic(
    net,
    data: dict[str, np.ndarray],
    epochs: int,
    lr: float,
    batch_size: int,
    critic_coef: float,
    rng: np.random.Generator,
    regret_coef: float = 0.0,
) -> list[dict]:
    """Actor learns the demonstrator's action labels (cross-entropy), critic learns discounted returns (MSE).

    With ``regret_coef`` k > 0 the actor's loss adds k E_pi[max Q - Q(a)], the teacher's
    regret expected under the actor (``data["regret"]``). A value-based teacher's argmax is
    nearly a tie among many actions (the median gap between its two best is about 0.001),
    so its labels alone say little; the regret term says which actions are bad, above all
    those that collide in the next step, and lets the actor pick any near-best one.
    SGD with momentum 0.9, like CrowdNav's imitation (Adam imitated no better).
    """
    opt = torch.optim.SGD(net.parameters(), lr=lr, momentum=0.9)
    if supported(net, opt):  # Table 1's trunk: the same steps in numpy (crowdplan.training.imitation_steps)
        return _imitate_in_numpy(ImitationSteps(net, opt), data, epochs, batch_size, critic_coef, rng, regret_coef)
    x = torch.from_numpy(data["state"])
    a = torch.from_numpy(data["action"])
    y = torch.from_numpy(data["value"])
    regret = torch.from_numpy(data["regret"]) if regret_coef > 0 else None
    history = []
    for _ in range(epochs):
        ce_sum = mse_sum = correct = regret_sum = 0.0
        for idx in _batches(len(x), batch_size, rng):
            logits, v = net(x[idx])
            ce = F.cross_entropy(logits, a[idx])
            mse = F.mse_loss(v, y[idx])
            loss = ce + critic_coef * mse
            if regret is not None:
                expected_regret = (torch.softmax(logits, dim=-1) * regret[idx]).sum(-1).mean()
                loss = loss + regret_coef * expected_regret
                regret_sum += expected_regret.item() * len(idx)
            opt.zero_grad()
            loss.backward()
            opt.step()
            ce_sum += ce.item() * len(idx)
            mse_sum += mse.item() * len(idx)
            correct += (logits.argmax(-1) == a[idx]).sum().item()
        n = max(len(x), 1)
        row = {"cross_entropy": ce_sum / n, "critic_mse": mse_sum / n, "accuracy": correct / n}
        if regret is not None:
            row["expected_regret"] = regret_sum / n
        history.append(row)
    return history


def _imitate_in_numpy(
    steps: ImitationSteps,
    data: dict[str, np.ndarray],
    epochs: int,
    batch_size: int,
    critic_coef: float,
    rng: np.random.Generator,
    regret_coef: float,
) -> list[dict]:
    """:func:`imitate_actor_critic`'s epochs through :class:`ImitationSteps`: same minibatches, same history."""
    x, a, y = data["state"], data["action"], data["value"]
    regret = data["regret"] if regret_coef > 0 else None
    history = []
    with flushing_denormals():  # see crowdplan.training.common
        for _ in range(epochs):
            sums = {"cross_entropy": 0.0, "critic_mse": 0.0, "correct": 0.0, "expected_regret": 0.0}
            for idx in _batches(len(x), batch_size, rng):
                out = steps.imitation_step(
                    x[idx], a[idx], y[idx], critic_coef, None if regret is None else regret[idx], regret_coef
                )
                for k, v in out.items():
                    sums[k] += v if k == "correct" else v * len(idx)
            n = max(len(x), 1)
            row = {"cross_entropy": sums["cross_entropy"] / n, "critic_mse": sums["critic_mse"] / n}
            row["accuracy"] = sums["correct"] / n
            if regret is not None:
                row["expected_regret"] = sums["expected_regret"] / n
            history.append(row)
    steps.write_back()
    return history


def orca_demonstrations(cfg: Config, rng: np.random.Generator, progress: bool, workers: int) -> list[EpisodeRecord]:
    """DVL's D: the qualified episodes of ORCA with a wider safety space (``dvl.il_safety_space_m``)."""
    demo_orca = OrcaPolicy(type(cfg.orca)(**{**cfg.orca.__dict__, "robot_safety_space_m": cfg.dvl.il_safety_space_m}))
    bar = progress_bar(cfg.dvl.il_episodes, 0, "dvl demonstrations (ORCA)", progress)
    seed = stream_seed(cfg.seed, "orca_demos")
    recs = collect_demonstrations(cfg, demo_orca, cfg.dvl.il_episodes, seed, rng, bar=bar, workers=workers)
    bar.close()
    return recs  # not empty: the config asks for at least 1 (config/limits.py)
