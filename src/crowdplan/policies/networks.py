"""Torch networks: A2CMP's shared-trunk actor-critic (paper Table 1). DVL's MLP is in :mod:`crowdplan.policies.mlp`."""

from __future__ import annotations

import torch
from torch import nn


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

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        z = torch.relu(self.linear2(torch.relu(self.linear1(x))))
        return self.actor(z), self.critic(z).squeeze(-1)


def build_network(
    encoder: str, input_dim: int, n_actions: int, hidden_sizes: tuple[int, int], architecture: dict | None = None
) -> nn.Module:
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
