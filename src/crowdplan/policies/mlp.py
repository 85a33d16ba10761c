"""A small numpy MLP with hand-written backpropagation, for deep V-learning.

DVL makes about a million tiny SGD steps (10000 episodes x 100 minibatches of
100). At that size PyTorch spends most of its time in dispatch and autograd
bookkeeping (about 1 ms a step here); the same maths in numpy takes a fraction
of that, which is what lets the full DVL training finish in minutes. The
update rule is exactly torch.optim.SGD's (momentum, no dampening).
"""

from __future__ import annotations

import numpy as np


class ShapeError(KeyError):
    """Saved weights do not fit the network; a KeyError (as a missing tensor is) whose text reads plainly."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else "shape mismatch"


# Bias and ReLU are applied in place throughout: the values are the same, but each fresh array of
# a few hundred kB is new memory that the kernel must fault in, and at DVL's sizes (81-810 rows)
# that cost as much as the matrix product (SARL's decision took 1.8x as long with fresh arrays).


def dense_forward(
    weights: list[np.ndarray], biases: list[np.ndarray], h: np.ndarray, last_relu: bool
) -> tuple[np.ndarray, list[np.ndarray]]:
    """A ReLU stack on rows (M, d_in); returns the output and every layer's input (for :func:`dense_backward`)."""
    acts = [h]
    last = len(weights) - 1
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        h = h @ w
        h += b  # in place: the same sums without a fresh (M, d_out) array (see below)
        if i < last or last_relu:
            np.maximum(h, 0.0, out=h)
        acts.append(h)
    return h, acts


def dense_backward(
    weights: list[np.ndarray], acts: list[np.ndarray], grad: np.ndarray, last_relu: bool
) -> tuple[list[np.ndarray], np.ndarray]:
    """Gradients [dW0, db0, dW1, ...] of a stack and the gradient of its input, given d(loss)/d(output)."""
    grads: list[tuple[np.ndarray, np.ndarray]] = []
    last = len(weights) - 1
    for i in range(last, -1, -1):
        if i < last or last_relu:
            grad = grad * (acts[i + 1] > 0.0)
        grads.append((acts[i].T @ grad, grad.sum(axis=0)))
        grad = grad @ weights[i].T
    grads.reverse()
    return [g for pair in grads for g in pair], grad


def init_dense(sizes: list[int], rng: np.random.Generator) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Weights (fan_in, fan_out) and biases with torch.nn.Linear's default initialisation range."""
    weights, biases = [], []
    for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
        bound = 1.0 / np.sqrt(fan_in)
        weights.append(rng.uniform(-bound, bound, size=(fan_in, fan_out)).astype(np.float32))
        biases.append(rng.uniform(-bound, bound, size=fan_out).astype(np.float32))
    return weights, biases


class NumpyRegressor:
    """Scalar regression network with hand-written gradients and torch-identical SGD with momentum.

    Subclasses provide :meth:`parameters` (a fixed order), :meth:`_mse_grads`
    (loss and gradients in that order), :meth:`state_dict` and ``_load_params``.
    """

    _momentum: list[np.ndarray] | None = None
    members = 1  # an ensemble (policies/ensemble_value.py) overrides it
    crowd_size_free = False

    def __call__(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def member_values(self, x: np.ndarray) -> np.ndarray:
        """One network: its values with a leading member axis of 1."""
        x = np.asarray(x, dtype=np.float32)
        return self(x[0] if x.ndim == 3 and x.shape[0] == 1 else x)[None]

    def architecture(self) -> dict | None:
        """Nothing beyond ``hidden_sizes`` is needed to rebuild a plain MLP."""
        return None

    def parameters(self) -> list[np.ndarray]:
        raise NotImplementedError

    def _mse_grads(self, x: np.ndarray, target: np.ndarray) -> tuple[float, list[np.ndarray]]:
        raise NotImplementedError

    def state_dict(self) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def _load_params(self, state: dict[str, np.ndarray]) -> None:
        raise NotImplementedError

    def sgd_mse_step(self, x: np.ndarray, target: np.ndarray, lr: float, momentum: float) -> float:
        """One SGD step on mean squared error; returns the loss before the step."""
        loss, flat = self._mse_grads(x, target)
        if self._momentum is None:
            self._momentum = [g.copy() for g in flat]
        else:
            for buf, g in zip(self._momentum, flat, strict=True):
                buf *= momentum
                buf += g
        for p, buf in zip(self.parameters(), self._momentum, strict=True):
            p -= lr * buf
        return loss

    def reset_optimizer(self) -> None:
        self._momentum = None

    def optimizer_state(self) -> dict[str, np.ndarray]:
        return {} if self._momentum is None else {f"momentum{i}": m for i, m in enumerate(self._momentum)}

    def load_state_dict(self, state: dict[str, np.ndarray], optimizer: dict[str, np.ndarray] | None = None) -> None:
        self._load_params(state)
        if optimizer:
            count = sum(1 for k in optimizer if k.startswith("momentum") and k[len("momentum") :].isdigit())
            buffers = [np.asarray(optimizer[f"momentum{i}"], dtype=np.float32).copy() for i in range(count)]
            self._momentum = buffers or None

    def copy_from(self, other: NumpyRegressor) -> None:
        """Copy another network's weights (not its optimiser state): the target-network sync."""
        for p, q in zip(self.parameters(), other.parameters(), strict=True):
            p[...] = q


class MLP(NumpyRegressor):
    """ReLU MLP with a scalar output: V(s) for inputs of shape (..., input_dim)."""

    def __init__(self, input_dim: int, hidden_sizes: tuple[int, ...], rng: np.random.Generator) -> None:
        self.input_dim = input_dim
        self.hidden_sizes = tuple(hidden_sizes)
        self.weights, self.biases = init_dense([input_dim, *hidden_sizes, 1], rng)
        self._momentum = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        h = np.asarray(x, dtype=np.float32)
        shape = h.shape[:-1]
        h = h.reshape(-1, self.input_dim)
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ w
            h += b
            if i < last:
                np.maximum(h, 0.0, out=h)
        return h.reshape(shape)

    def _mse_grads(self, x: np.ndarray, target: np.ndarray) -> tuple[float, list[np.ndarray]]:
        """Mean squared error and its gradients, in :meth:`parameters` order."""
        out, acts = dense_forward(self.weights, self.biases, np.asarray(x, dtype=np.float32), last_relu=False)
        err = out[:, 0] - target.astype(np.float32)
        grads, _ = dense_backward(self.weights, acts, (2.0 / err.shape[0]) * err[:, None], last_relu=False)
        return float(np.mean(err * err)), grads

    def parameters(self) -> list[np.ndarray]:
        return [p for pair in zip(self.weights, self.biases, strict=True) for p in pair]

    def state_dict(self) -> dict[str, np.ndarray]:
        out = {}
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            out[f"layer{i}.weight"] = w
            out[f"layer{i}.bias"] = b
        return out

    def _load_params(self, state: dict[str, np.ndarray]) -> None:
        extra = sorted(set(state) - {f"layer{i}.{p}" for i in range(len(self.weights)) for p in ("weight", "bias")})
        if extra:
            raise ShapeError(f"{extra[0]} is not a tensor of this {len(self.weights)}-layer network")
        for i in range(len(self.weights)):
            w, b = np.asarray(state[f"layer{i}.weight"]), np.asarray(state[f"layer{i}.bias"])
            for name, got, want in ((f"layer{i}.weight", w, self.weights[i]), (f"layer{i}.bias", b, self.biases[i])):
                if got.shape != want.shape:  # name the tensor that differs, not only the first layer's weight
                    raise ShapeError(f"{name} has shape {got.shape}, expected {want.shape}")
            self.weights[i] = w.astype(np.float32).copy()
            self.biases[i] = b.astype(np.float32).copy()
