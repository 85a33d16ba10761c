"""Torch networks: A2CMP's shared-trunk actor-critic (paper Table 1). DVL's MLP is in :mod:`crowdplan.policies.mlp`."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
import torch
from torch import nn

if TYPE_CHECKING:
    from crowdplan.policies.attention import AttentionActorCritic

NumpyForward = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray | None]]
ActorCriticNet: TypeAlias = "ActorCritic | AttentionActorCritic"  # A2CMP's two trunks: Table 1's MLP or attention


def numpy_linear(layer: nn.Linear) -> tuple[np.ndarray, np.ndarray]:
    """A float32 copy of a linear layer for numpy inference: W transposed to (in, out), and b."""
    return layer.weight.detach().numpy().astype(np.float32).T.copy(), layer.bias.detach().numpy().astype(np.float32)


class ActorCritic(nn.Module):
    """Table 1: Linear 1 (9+5N -> 128), ReLU, Linear 2 (128 -> 256), ReLU, critic (256 -> 1), actor (256 -> 81).

    ``forward`` returns the actor's logits; the softmax of §IV.A is applied by
    the callers (``log_softmax`` in the losses, ``softmax`` when acting).
    """

    crowd_size_free = False  # reads exactly the crowd size it was trained on
    last_attention = None  # no attention weights (the attention trunk keeps its last ones)

    def __init__(self, input_dim: int, n_actions: int = 81, hidden_sizes: tuple[int, int] = (128, 256)) -> None:
        super().__init__()
        h1, h2 = hidden_sizes
        self.linear1 = nn.Linear(input_dim, h1)
        self.linear2 = nn.Linear(h1, h2)
        self.critic = nn.Linear(h2, 1)
        self.actor = nn.Linear(h2, n_actions)
        self.input_dim = input_dim
        self.n_actions = n_actions
        self.hidden_sizes = (h1, h2)

    def architecture(self) -> None:
        """Nothing beyond ``input_dim`` and ``hidden_sizes`` rebuilds it (the attention trunk returns its sizes)."""
        return None

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        z = torch.relu(self.linear2(torch.relu(self.linear1(x))))
        return self.actor(z), self.critic(z).squeeze(-1)

    def numpy_forward(self) -> NumpyForward:
        """A float32 numpy copy of :meth:`forward`: ``f(x) -> (logits, values, None)`` (no attention).

        At batch size 1 PyTorch's per-call overhead is most of a decision's cost; the same
        four matrix products in numpy take a fraction of it.
        """
        layers = (self.linear1, self.linear2, self.actor, self.critic)
        (w1, b1), (w2, b2), (wa, ba), (wc, bc) = map(numpy_linear, layers)

        def forward(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, None]:
            z = np.maximum(np.maximum(x @ w1 + b1, 0.0) @ w2 + b2, 0.0)
            return z @ wa + ba, (z @ wc + bc)[:, 0], None

        return forward


def build_network(
    encoder: str, input_dim: int, n_actions: int, hidden_sizes: tuple[int, int], architecture: dict | None = None
) -> ActorCriticNet:
    """Table 1's MLP (``"mlp"``) or the attention trunk (``"attention"``, any crowd size)."""
    if encoder == "attention":
        from crowdplan.policies.attention import AttentionActorCritic

        arch = architecture or {}
        return AttentionActorCritic(
            n_actions,
            hidden_sizes,
            tuple(arch.get("embed_sizes", (150, 100))),
            int(arch.get("attention_hidden", 100)),
            tuple(arch.get("feature_sizes", (100, 50))),
        )
    return ActorCritic(input_dim, n_actions, hidden_sizes)
