"""A fixed-capacity ring buffer of transitions, as named numpy arrays."""

from __future__ import annotations

import numpy as np


class ReplayMemory:
    """Replay memory E: oldest entries are overwritten once ``capacity`` is reached.

    Args:
        capacity: maximum number of transitions (paper: 100000).
        fields: name -> (per-item shape, dtype).
    """

    def __init__(self, capacity: int, fields: dict[str, tuple[tuple[int, ...], str]]) -> None:
        self.capacity = int(capacity)
        self.fields = fields
        self.data = {k: np.zeros((self.capacity, *shape), dtype=dtype) for k, (shape, dtype) in fields.items()}
        self.size = 0
        self.pos = 0

    def __len__(self) -> int:
        return self.size

    def push(self, **items: np.ndarray) -> np.ndarray:
        """Append a batch of transitions (every field with the same leading length); returns their slots."""
        n = len(next(iter(items.values())))
        if set(items) != set(self.fields):
            raise KeyError(f"memory fields are {sorted(self.fields)}, got {sorted(items)}")
        if n >= self.capacity:
            items = {k: v[-self.capacity :] for k, v in items.items()}
            n = self.capacity
        idx = (self.pos + np.arange(n)) % self.capacity
        for k, v in items.items():
            self.data[k][idx] = v
        self.pos = int((self.pos + n) % self.capacity)
        self.size = int(min(self.size + n, self.capacity))
        return idx

    def sample(self, rng: np.random.Generator, batch_size: int) -> dict[str, np.ndarray]:
        """A uniform random minibatch (with replacement)."""
        return self.take(self.sample_slots(rng, batch_size))

    def sample_slots(self, rng: np.random.Generator, batch_size: int) -> np.ndarray:
        """The slots of a uniform random minibatch (with replacement); what :meth:`sample` draws."""
        return rng.integers(0, self.size, size=batch_size)

    def take(self, slots: np.ndarray, fields: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
        """The rows at ``slots`` of ``fields`` (every field by default)."""
        return {k: self.data[k][slots] for k in fields or self.data}

    def all(self) -> dict[str, np.ndarray]:
        return {k: v[: self.size] for k, v in self.data.items()}

    def state_arrays(self) -> dict[str, np.ndarray]:
        """The filled part of each field, oldest first (for checkpoints)."""
        order = self.state_order()
        return {k: v[order] for k, v in self.data.items()}

    def state_order(self) -> np.ndarray:
        """The filled slots, oldest first: the row order of :meth:`state_arrays`."""
        return (np.arange(self.size) + (self.pos if self.size == self.capacity else 0)) % self.capacity

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        for v in self.data.values():
            v[:] = 0
        self.size = 0
        self.pos = 0
        if arrays and len(next(iter(arrays.values()))):
            self.push(**arrays)
