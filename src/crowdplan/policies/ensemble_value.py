"""An ensemble of CADRL value MLPs for deep V-learning: V is the mean of K members.

Why: DVL's one-step lookahead compares 81 next states whose true values differ by
about 0.001-0.01, the size of one network's fitting error, so the argmax follows
that error and the robot weaves (docs/paper-choices.md). Averaging K networks with
independent initialisations and minibatches shrinks the error that is not shared
by about sqrt(K) at K times the arithmetic, done as one stacked numpy pass.

Weights are stacked: layer i is (K, fan_in, fan_out), its bias (K, fan_out).
"""

from __future__ import annotations

import numpy as np

from crowdplan.policies.mlp import MLP, init_dense


class EnsembleMLP(MLP):
    """K ReLU MLPs of the same sizes side by side; ``__call__`` gives their mean value.

    Parameters, ``state_dict`` and loading are :class:`MLP`'s, on stacked arrays.
    """

    def __init__(self, input_dim: int, hidden_sizes: tuple[int, ...], members: int, rng: np.random.Generator) -> None:
        if members < 1:
            raise ValueError(f"an ensemble needs at least one member, got {members}")
        self.input_dim = input_dim
        self.hidden_sizes = tuple(hidden_sizes)
        self.members = int(members)
        inits = [init_dense([input_dim, *hidden_sizes, 1], rng) for _ in range(members)]
        n_layers = len(hidden_sizes) + 1
        self.weights = [np.stack([w[i] for w, _ in inits]) for i in range(n_layers)]
        self.biases = [np.stack([b[i] for _, b in inits]) for i in range(n_layers)]
        self._momentum = None
        self._adam = None

    def _stack_forward(self, h: np.ndarray, keep: bool) -> tuple[np.ndarray, list[np.ndarray]]:
        """Rows (M, d) go through every member; per-member rows (K, M, d) through their own. Out (K, M)."""
        acts = [h]
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ w + b[:, None, :]
            if i < last:
                h = np.maximum(h, 0.0)
            if keep:
                acts.append(h)
        return h[..., 0], acts

    def member_values(self, x: np.ndarray) -> np.ndarray:
        """Each member's value: (K, ...) for inputs (..., d), or (K, B) for per-member inputs (K, B, d)."""
        x = np.asarray(x, dtype=np.float32)
        if x.ndim == 3 and x.shape[0] == self.members:
            return self._stack_forward(x, keep=False)[0]
        shape = x.shape[:-1]
        out, _ = self._stack_forward(x.reshape(-1, self.input_dim), keep=False)
        return out.reshape(self.members, *shape)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.member_values(x).mean(axis=0)

    def _mse_grads(self, x: np.ndarray, target: np.ndarray) -> tuple[float, list[np.ndarray]]:
        """Each member's own mean squared error on its minibatch (K, B, d), or all on one batch (B, d)."""
        x = np.asarray(x, dtype=np.float32)
        k = self.members
        if x.ndim == 2:
            x = np.broadcast_to(x, (k, *x.shape))
        target = np.broadcast_to(np.asarray(target, dtype=np.float32), x.shape[:2])
        out, acts = self._stack_forward(x, keep=True)
        err = out - target  # (K, B)
        grad = (2.0 / err.shape[1]) * err[..., None]
        grads: list[tuple[np.ndarray, np.ndarray]] = []
        last = len(self.weights) - 1
        for i in range(last, -1, -1):
            if i < last:
                grad = grad * (acts[i + 1] > 0.0)
            grads.append((np.swapaxes(acts[i], 1, 2) @ grad, grad.sum(axis=1)))
            grad = grad @ np.swapaxes(self.weights[i], 1, 2)
        grads.reverse()
        # The sum of the members' losses, so each member steps exactly as it would alone.
        return float(np.mean(err * err)), [g for pair in grads for g in pair]
