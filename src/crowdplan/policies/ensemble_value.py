"""An ensemble of CADRL value MLPs for deep V-learning: V is the mean of K members.

Why: DVL's one-step lookahead compares 81 next states whose true values differ by
about 0.001-0.01, the size of one network's fitting error, so the argmax follows
that error and the robot weaves (docs/paper-choices.md). Averaging K networks with
independent initialisations and minibatches shrinks the error that is not shared
by about sqrt(K) at K times the arithmetic, done as one stacked numpy pass.

Weights are stacked: layer i is (K, fan_in, fan_out), its bias (K, fan_out).
The members run one after another (a thread per member was measured as no gain:
docs/paper-choices.md, "Tried, not adopted").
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

    # Members run one after another as plain 2-D matrix products: numpy's stacked (K, M, d)
    # matmul with a transposed operand was about 1.3-1.7x slower here at these sizes.
    def _member_forward(self, m: int, h: np.ndarray, acts: list[np.ndarray] | None = None) -> np.ndarray:
        """Member m on rows (M, d): its values (M,), each layer's input appended to ``acts`` if given."""
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            if acts is not None:
                acts.append(h)
            h = h @ w[m]
            h += b[m]  # in place, as in mlp.py
            if i < last:
                np.maximum(h, 0.0, out=h)
        return h[:, 0]

    def member_values(self, x: np.ndarray) -> np.ndarray:
        """Each member's value: (K, ...) for inputs (..., d), or (K, B) for per-member inputs (K, B, d)."""
        x = np.asarray(x, dtype=np.float32)
        if x.ndim == 3 and x.shape[0] == self.members:
            return np.stack([self._member_forward(m, x[m]) for m in range(self.members)])
        shape = x.shape[:-1]
        rows = x.reshape(-1, self.input_dim)
        out = np.stack([self._member_forward(m, rows) for m in range(self.members)])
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
        grads = [np.empty_like(p) for p in self.parameters()]  # stacked, in parameters() order

        def member(m: int) -> float:
            acts: list[np.ndarray] = []
            err = self._member_forward(m, x[m], acts) - target[m]
            grad = (2.0 / err.shape[0]) * err[:, None]
            for i in range(len(self.weights) - 1, -1, -1):
                if i < len(self.weights) - 1:
                    grad *= acts[i + 1] > 0.0  # acts[i + 1] is layer i's ReLU output
                np.matmul(acts[i].T, grad, out=grads[2 * i][m])
                grads[2 * i + 1][m] = grad.sum(axis=0)
                if i:
                    grad = grad @ self.weights[i][m].T
            return float(err @ err)

        self.member_sq = [member(m) for m in range(k)]  # each member's sum of squared errors, in order
        # The sum of the members' losses, so each member steps exactly as it would alone.
        return member_mean(self.member_sq, x.shape[1]), grads

    def members_view(self, start: int, stop: int) -> EnsembleMLP:
        """Members ``start..stop-1`` as an ensemble of their own that shares these arrays (weights and
        momentum): its SGD steps move exactly those members, as steps of this whole ensemble would."""
        if self._momentum is None:  # zeros: a first step's 0.9 * 0 + g is exactly g, as here
            self._momentum = [np.zeros_like(p) for p in self.parameters()]
        params = [a[start:stop] for a in self.parameters()]
        return EnsembleMLP.on_arrays(params, [m[start:stop] for m in self._momentum])

    @staticmethod
    def on_arrays(params: list[np.ndarray], momentum: list[np.ndarray]) -> EnsembleMLP:
        """An ensemble on stacked arrays ``[W0, b0, W1, b1, ...]`` and their momentum, without copying."""
        net = object.__new__(EnsembleMLP)
        net.weights, net.biases, net._momentum = list(params[0::2]), list(params[1::2]), list(momentum)
        net.members, net.input_dim = params[0].shape[0], params[0].shape[1]
        net.hidden_sizes = tuple(w.shape[2] for w in net.weights[:-1])
        return net


def member_mean(member_sq: list[float], rows: int) -> float:
    """The ensemble's loss from its members' sums of squared errors, added in member order.

    A plain loop, not ``sum()``: Python 3.12's ``sum`` compensates float rounding, so it would not
    give the sequential sum that one process adds (and the bit-identical tests compare)."""
    sq = 0.0
    for v in member_sq:
        sq += v
    return sq / rows / len(member_sq)
