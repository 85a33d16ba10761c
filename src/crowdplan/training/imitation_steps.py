"""Imitation's minibatch steps (Algorithm 3 line 2) on Table 1's MLP trunk, in numpy.

Why: the imitation phase makes about 62000 SGD steps on minibatches of 100 (50 epochs over
some 124000 demonstrated states), and through torch each costs about 5 ms, most of it
dispatch and autograd bookkeeping around some 17 M multiply-adds. The same loss
(cross-entropy on the teacher's labels, the critic's MSE and the teacher's expected regret,
as :func:`crowdplan.training.imitation.imitate_actor_critic` defines it) with hand-written
gradients and torch's SGD rule takes a fraction of that. Only the sums inside the matrix
products may round differently (tests/training/test_imitation_steps.py compares the paths).

It reuses :class:`crowdplan.training.experience_updates.ExperienceSteps`'s forward pass,
backward pass and optimiser update; torch stays the source of truth for the weights.
"""

from __future__ import annotations

import numpy as np

from crowdplan.training.experience_updates import ExperienceSteps


class ImitationSteps(ExperienceSteps):
    """Minibatch imitation steps of an :class:`ActorCritic` and its SGD optimiser."""

    def imitation_step(
        self,
        x: np.ndarray,
        action: np.ndarray,
        value: np.ndarray,
        critic_coef: float,
        regret: np.ndarray | None = None,
        regret_coef: float = 0.0,
    ) -> dict[str, float]:
        """One step on ce + c_critic mse (+ k E_pi[regret]); returns the terms and correct count before it."""
        n = x.shape[0]
        logits, values, z1, z2 = self.forward(x)
        shifted = logits - logits.max(axis=1, keepdims=True)
        exp = np.exp(shifted)
        total = exp.sum(axis=1, keepdims=True)
        probs = exp / total
        rows = np.arange(n)
        ce = float((np.log(total[:, 0]) - shifted[rows, action]).sum() / n)
        err = values - value
        mse = float((err * err).sum() / n)
        g_logits = probs / np.float32(n)  # d ce / d logits = (p - onehot) / n
        g_logits[rows, action] -= np.float32(1.0 / n)
        out = {"cross_entropy": ce, "critic_mse": mse, "correct": float((logits.argmax(axis=1) == action).sum())}
        if regret is not None and regret_coef > 0:
            expected = (probs * regret).sum(axis=1)  # d/d logits_j of sum_k p_k r_k = p_j (r_j - sum_k p_k r_k)
            g_logits += (np.float32(regret_coef / n) * probs) * (regret - expected[:, None])
            out["expected_regret"] = float(expected.sum() / n)
        g_values = (np.float32(2.0 * critic_coef / n) * err).astype(np.float32)
        self._grads(x, z1, z2, g_logits.astype(np.float32), g_values)
        self._apply()
        return out
