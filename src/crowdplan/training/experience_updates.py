"""Algorithm 3's per-experience updates (``a2cmp.update_per = "experience"``) in numpy.

Why: lines 17-25 update the networks once per experience, so a minibatch of L = 100 is 100
single-row steps. Through torch each such step (forward, Eq. 26's loss, backward, Adam) costs
about 5 ms of dispatch and autograd bookkeeping for about 0.1 M multiply-adds, and the paper's
ablation ran at about one episode per second. Here the same maths runs on Table 1's MLP trunk
with hand-written gradients and torch's own Adam (or SGD with momentum) update rule, each
operation in torch's order; only the sums inside the matrix products may round differently
(tests/training/test_experience_updates.py compares the two paths step by step), and subnormal
floats are flushed to zero during the steps (:func:`crowdplan.training.common.flushing_denormals`).

The torch module and optimiser stay the source of truth: weights and optimiser state are
copied in before a minibatch's steps and written back after, so checkpoints, resume and
acting are unchanged. Any other trunk (attention) or optimiser setting keeps the torch path.
"""

from __future__ import annotations

import numpy as np
import torch

from crowdplan.config.training import A2CMPConfig
from crowdplan.policies.networks import ActorCritic
from crowdplan.training.common import flushing_denormals


def supported(net: torch.nn.Module, optimizer: torch.optim.Optimizer) -> bool:
    """Whether :class:`ExperienceSteps` reproduces this network and optimiser (else use torch)."""
    if type(net) is not ActorCritic or len(optimizer.param_groups) != 1:
        return False
    g = optimizer.param_groups[0]
    if [id(p) for p in g["params"]] != [id(p) for p in net.parameters()] or g.get("weight_decay", 0.0):
        return False
    if isinstance(optimizer, torch.optim.Adam):
        return not (g["amsgrad"] or g["maximize"] or g.get("capturable") or g.get("differentiable"))
    if isinstance(optimizer, torch.optim.SGD):
        return not (g["nesterov"] or g["dampening"] or g["maximize"])
    return False


class ExperienceSteps:
    """One minibatch's per-experience updates of an :class:`ActorCritic` and its optimiser.

    ``__init__`` copies the weights and optimiser state out of torch; :meth:`step` applies
    one update on rows ``x`` (B, d); :meth:`write_back` puts everything back into torch.
    """

    def __init__(self, net: torch.nn.Module, optimizer: torch.optim.Optimizer) -> None:
        self.optimizer = optimizer
        self.params = list(net.parameters())
        # Every tensor is a view into one flat buffer, so the optimiser's update is a dozen
        # numpy operations on one array rather than a dozen on each of eight (same values).
        shapes = [tuple(t.shape) for t in self.params]
        self.flat_p, self.p = _flat([t.detach().numpy() for t in self.params], shapes)  # W (out, in), b
        self.flat_g, self.g = _flat([np.zeros(s, np.float32) for s in shapes], shapes)
        self._tmp = np.empty_like(self.flat_p), np.empty_like(self.flat_p)
        group = optimizer.param_groups[0]
        self.lr, self.adam = float(group["lr"]), isinstance(optimizer, torch.optim.Adam)
        state = [optimizer.state.get(t, {}) for t in self.params]

        def buffers(key: str) -> tuple[np.ndarray, list[np.ndarray]]:
            return _flat([_state(st, key, shape) for st, shape in zip(state, shapes, strict=True)], shapes)

        if self.adam:
            self.beta1, self.beta2 = (float(b) for b in group["betas"])
            self.eps = float(group["eps"])
            self.t = float(state[0]["step"]) if state[0] else 0.0
            (self.flat_m, self.m), (self.flat_v, self.v) = buffers("exp_avg"), buffers("exp_avg_sq")
        else:
            self.momentum = float(group["momentum"])
            self.has_buf = all(st.get("momentum_buffer") is not None for st in state)
            self.flat_buf, self.buf = buffers("momentum_buffer")

    def forward(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Logits, values and the two hidden layers' outputs on rows (B, d), as ``ActorCritic.forward``."""
        w1, b1, w2, b2, wc, bc, wa, ba = self.p
        z1 = x @ w1.T
        z1 += b1
        np.maximum(z1, 0.0, out=z1)
        z2 = z1 @ w2.T
        z2 += b2
        np.maximum(z2, 0.0, out=z2)
        return z2 @ wa.T + ba, (z2 @ wc.T + bc)[:, 0], z1, z2

    def step(
        self,
        x: np.ndarray,
        action: np.ndarray,
        target: np.ndarray,
        entropy_coef: float,
        critic_coef: float,
        behaviour_prob: np.ndarray | None = None,
        ratio_clip: float = 1.0,
        normalize_advantage: bool = False,
        advantage_stats: tuple[float, float] | None = None,
    ) -> dict[str, float]:
        """One update on Eq. 26's loss, as :func:`crowdplan.training.losses.a2cmp_losses` defines it.

        Returns the loss terms before the update, as the torch path reports them.
        """
        n = x.shape[0]
        logits, values, z1, z2 = self.forward(x)
        adv_raw = target - values
        adv = adv_raw
        if normalize_advantage and advantage_stats is not None:
            adv = (adv_raw - np.float32(advantage_stats[0])) / np.float32(advantage_stats[1] + 1e-8)
        elif normalize_advantage and n > 1:
            adv = (adv_raw - adv_raw.mean()) / (adv_raw.std(ddof=1) + np.float32(1e-8))
        shifted = logits - logits.max(axis=1, keepdims=True)
        log_probs = shifted - np.log(np.exp(shifted).sum(axis=1, keepdims=True))
        probs = np.exp(log_probs)
        entropy = -(probs * log_probs).sum(axis=1)
        rows = np.arange(n)
        chosen = log_probs[rows, action]
        one_hot_minus_p = -probs
        one_hot_minus_p[rows, action] += 1.0
        if behaviour_prob is None:
            surrogate, weight = chosen * adv, adv  # d(chosen)/d(logits) = onehot - p
        else:
            ratio = np.exp(chosen - np.log(np.maximum(behaviour_prob, np.float32(1e-8))))
            clipped = np.minimum(ratio, np.float32(ratio_clip))
            surrogate, weight = clipped * adv, np.where(ratio <= ratio_clip, ratio * adv, 0.0)
        mean_entropy = entropy.sum() / n  # sum / n: ndarray.mean's Python overhead is most of its cost here
        policy_loss = -(surrogate.sum() / n) - entropy_coef * mean_entropy
        critic_loss = (adv_raw * adv_raw).sum() / n
        # d(policy_loss)/d(logits): -weight (onehot - p) / n, and the entropy bonus's
        # d(-beta H)/d(logits) = beta p (log p + H) / n.
        g_logits = one_hot_minus_p * (-weight / n)[:, None]
        g_logits += (entropy_coef / n) * probs * (log_probs + entropy[:, None])
        g_values = (-2.0 * critic_coef / n) * adv_raw
        self._grads(x, z1, z2, g_logits.astype(np.float32), g_values.astype(np.float32))
        self._apply()
        return {
            "total": float(policy_loss + critic_coef * critic_loss),
            "policy": float(policy_loss),
            "critic": float(critic_loss),
            "entropy": float(mean_entropy),
            "advantage": float(adv.sum() / n),
        }

    def _grads(self, x: np.ndarray, z1: np.ndarray, z2: np.ndarray, g_logits: np.ndarray, g_values: np.ndarray) -> None:
        """Backpropagation through the two heads and the trunk, into ``self.g`` (parameter order)."""
        _, _, w2, _, wc, _, wa, _ = self.p
        g_w1, g_b1, g_w2, g_b2, g_wc, g_bc, g_wa, g_ba = self.g
        g_z2 = g_logits @ wa
        g_z2 += g_values[:, None] * wc
        g_z2 *= z2 > 0.0
        g_z1 = g_z2 @ w2
        g_z1 *= z1 > 0.0
        np.dot(g_z1.T, x, out=g_w1)  # np.dot: BLAS even when the inner size is 1 (matmul is 5x slower there)
        np.sum(g_z1, axis=0, out=g_b1)
        np.dot(g_z2.T, z1, out=g_w2)
        np.sum(g_z2, axis=0, out=g_b2)
        np.dot(g_values[None, :], z2, out=g_wc)
        np.sum(g_values, axis=0, keepdims=True, out=g_bc)
        np.dot(g_logits.T, z2, out=g_wa)
        np.sum(g_logits, axis=0, out=g_ba)

    def _apply(self) -> None:
        """torch.optim.Adam's or SGD's single-tensor update on ``self.g``, operation by operation."""
        p, g, (a, b) = self.flat_p, self.flat_g, self._tmp
        if not self.adam:
            if not self.momentum:  # torch keeps no buffer then
                np.multiply(g, np.float32(self.lr), out=a)
            elif not self.has_buf:  # the first step: buffer = gradient
                self.flat_buf[...] = g
                self.has_buf = True
                np.multiply(self.flat_buf, np.float32(self.lr), out=a)
            else:
                self.flat_buf *= np.float32(self.momentum)
                self.flat_buf += g
                np.multiply(self.flat_buf, np.float32(self.lr), out=a)
            p -= a
            return
        self.t += 1.0
        bias1, bias2 = 1.0 - self.beta1**self.t, 1.0 - self.beta2**self.t
        step_size, bias2_sqrt = self.lr / bias1, bias2**0.5
        m, v = self.flat_m, self.flat_v
        np.subtract(g, m, out=a)  # lerp_(g, 1 - beta1) with a weight below 0.5: m + w (g - m)
        a *= np.float32(1.0 - self.beta1)
        m += a
        v *= np.float32(self.beta2)  # mul_(beta2).addcmul_(g, g, value=1 - beta2): v + (w g) g
        np.multiply(g, np.float32(1.0 - self.beta2), out=a)
        a *= g
        v += a
        np.sqrt(v, out=b)  # denom = sqrt(v) / sqrt(bias2) + eps
        b /= np.float32(bias2_sqrt)
        b += np.float32(self.eps)
        np.multiply(m, np.float32(-step_size), out=a)  # addcdiv_(m, denom, value=-step): p + (value m) / denom
        a /= b
        p += a

    def write_back(self) -> None:
        """Weights and optimiser state into the torch module and optimiser."""
        with torch.no_grad():
            for t, p in zip(self.params, self.p, strict=True):
                t.copy_(torch.from_numpy(p))
        for i, t in enumerate(self.params):
            if self.adam:
                self.optimizer.state[t] = {
                    "step": torch.tensor(self.t, dtype=torch.float32),
                    "exp_avg": torch.from_numpy(self.m[i].copy()),
                    "exp_avg_sq": torch.from_numpy(self.v[i].copy()),
                }
            elif self.momentum and self.has_buf:
                self.optimizer.state[t] = {"momentum_buffer": torch.from_numpy(self.buf[i].copy())}


def _flat(arrays: list[np.ndarray], shapes: list[tuple[int, ...]]) -> tuple[np.ndarray, list[np.ndarray]]:
    """A float32 copy of ``arrays`` in one flat buffer, and a view of it shaped as each."""
    flat = np.concatenate([np.asarray(a, dtype=np.float32).ravel() for a in arrays])
    views, offset = [], 0
    for shape in shapes:
        size = int(np.prod(shape))
        views.append(flat[offset : offset + size].reshape(shape))
        offset += size
    return flat, views


def _state(state: dict, key: str, shape: tuple[int, ...]) -> np.ndarray:
    """An optimiser buffer as float32, zeros before the first step."""
    if state.get(key) is not None:
        return state[key].detach().numpy()
    return np.zeros(shape, np.float32)


def update_per_experience(
    net: torch.nn.Module, optimizer: torch.optim.Optimizer, batch: dict[str, np.ndarray], ac: A2CMPConfig
) -> dict[str, float]:
    """Lines 17-25 on one minibatch: the advantages' statistics before the first step, then one step per row.

    ``net`` is an :class:`ActorCritic` that :func:`supported` accepted.

    Returns the last step's losses as the torch path logs them.
    """
    steps = ExperienceSteps(net, optimizer)
    x, target = batch["state"], batch["target"]
    adv = target - steps.forward(x)[1]
    stats = (float(adv.mean()), float(adv.std(ddof=1))) if len(adv) > 1 else (0.0, 1.0)
    mu = batch["behaviour_prob"] if ac.policy_loss == "ratio" else None
    out: dict[str, float] = {}
    with flushing_denormals():
        for i in range(len(x)):
            row = slice(i, i + 1)
            out = steps.step(
                x[row],
                batch["action"][row],
                target[row],
                ac.entropy_coef,
                ac.critic_coef,
                None if mu is None else mu[row],
                ac.ratio_clip,
                ac.normalize_advantage,
                stats,
            )
    steps.write_back()
    return {f"losses/{k}": v for k, v in out.items()}
