"""A small numpy MLP with hand-written backpropagation, for deep V-learning.

DVL makes about a million tiny SGD steps (10000 episodes x 100 minibatches of
100). At that size PyTorch spends most of its time in dispatch and autograd
bookkeeping (about 1 ms a step here); the same maths in numpy takes a fraction
of that, which is what lets the full DVL training finish in minutes. The
update rule is exactly torch.optim.SGD's (momentum, no dampening).
"""

from __future__ import annotations

import numpy as np


class MLP:
    """ReLU MLP with a scalar output: V(s) for inputs of shape (..., input_dim)."""

    def __init__(self, input_dim: int, hidden_sizes: tuple[int, ...], rng: np.random.Generator) -> None:
        sizes = [input_dim, *hidden_sizes, 1]
        self.input_dim = input_dim
        self.hidden_sizes = tuple(hidden_sizes)
        self.weights: list[np.ndarray] = []
        self.biases: list[np.ndarray] = []
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
            bound = 1.0 / np.sqrt(fan_in)  # torch.nn.Linear's default initialisation range
            self.weights.append(rng.uniform(-bound, bound, size=(fan_in, fan_out)).astype(np.float32))
            self.biases.append(rng.uniform(-bound, bound, size=fan_out).astype(np.float32))
        self._momentum: list[np.ndarray] | None = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        h = np.asarray(x, dtype=np.float32)
        shape = h.shape[:-1]
        h = h.reshape(-1, self.input_dim)
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ w + b
            if i < last:
                np.maximum(h, 0.0, out=h)
        return h.reshape(shape)

    def sgd_mse_step(self, x: np.ndarray, target: np.ndarray, lr: float, momentum: float) -> float:
        """One SGD step on mean squared error; returns the loss before the step."""
        acts = [np.asarray(x, dtype=np.float32)]
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            z = acts[-1] @ w + b
            acts.append(np.maximum(z, 0.0) if i < last else z)
        err = acts[-1][:, 0] - target.astype(np.float32)
        n = err.shape[0]
        grad = (2.0 / n) * err[:, None]
        grads: list[tuple[np.ndarray, np.ndarray]] = []
        for i in range(last, -1, -1):
            grads.append((acts[i].T @ grad, grad.sum(axis=0)))
            if i > 0:
                grad = (grad @ self.weights[i].T) * (acts[i] > 0.0)
        grads.reverse()
        flat = [g for pair in grads for g in pair]
        params = self.parameters()
        if self._momentum is None:
            self._momentum = [g.copy() for g in flat]
        else:
            for buf, g in zip(self._momentum, flat, strict=True):
                buf *= momentum
                buf += g
        for p, buf in zip(params, self._momentum, strict=True):
            p -= lr * buf
        return float(np.mean(err * err))

    def parameters(self) -> list[np.ndarray]:
        return [p for pair in zip(self.weights, self.biases, strict=True) for p in pair]

    def reset_optimizer(self) -> None:
        self._momentum = None

    def state_dict(self) -> dict[str, np.ndarray]:
        out = {}
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            out[f"layer{i}.weight"] = w
            out[f"layer{i}.bias"] = b
        return out

    def optimizer_state(self) -> dict[str, np.ndarray]:
        return {} if self._momentum is None else {f"momentum{i}": m for i, m in enumerate(self._momentum)}

    def load_state_dict(self, state: dict[str, np.ndarray], optimizer: dict[str, np.ndarray] | None = None) -> None:
        for i in range(len(self.weights)):
            w, b = np.asarray(state[f"layer{i}.weight"]), np.asarray(state[f"layer{i}.bias"])
            if w.shape != self.weights[i].shape or b.shape != self.biases[i].shape:
                raise KeyError(f"layer{i} has shape {w.shape}, expected {self.weights[i].shape}")
            self.weights[i] = w.astype(np.float32).copy()
            self.biases[i] = b.astype(np.float32).copy()
        if optimizer:
            self._momentum = [
                np.asarray(optimizer[f"momentum{i}"], dtype=np.float32).copy() for i in range(len(optimizer))
            ]

    def copy_from(self, other: MLP) -> None:
        self.weights = [w.copy() for w in other.weights]
        self.biases = [b.copy() for b in other.biases]
