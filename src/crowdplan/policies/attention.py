"""A crowd-size-independent actor-critic: SARL-style attention pooling as A2CMP's trunk.

The paper's Table 1 network reads a fixed concatenation of N humans, which its
conclusion names as a weakness. Here each robot-human pair is embedded by a
shared MLP, an attention score per human (from its embedding and the crowd's
mean embedding, as in SARL, Chen et al. 2019) weights a pooled crowd feature,
and Table 1's two hidden layers and heads act on [robot state, crowd feature].
The same weights therefore serve any number of humans, including numbers never
seen in training.

The input is the flat robot-centred joint state of
:func:`crowdplan.policies.features.joint_state` (9 robot values, then 5 per
human), so memories, losses and the policy wrapper are shared with the MLP.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from crowdplan import types as T
from crowdplan.policies.networks import numpy_linear

PAD_RADIUS = T.ABSENT_RADIUS  # radius of a padding row: a minibatch of mixed crowd sizes pads each state to one width


def pad_entities(x: np.ndarray, width: int) -> np.ndarray:
    """Flat joint states (..., 9 + 5N) padded to ``width`` values with rows the attention ignores."""
    missing = width - x.shape[-1]
    if missing < 0 or missing % T.HUMAN_DIM:
        raise ValueError(f"cannot pad a joint state of {x.shape[-1]} values to {width}")
    if not missing:
        return x
    pad = np.zeros((*x.shape[:-1], missing // T.HUMAN_DIM, T.HUMAN_DIM), dtype=x.dtype)
    pad[..., T.H_RADIUS] = PAD_RADIUS
    return np.concatenate([x, pad.reshape(*x.shape[:-1], missing)], axis=-1)


def _mlp(sizes: tuple[int, ...], last_relu: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2 or last_relu:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class AttentionActorCritic(nn.Module):
    """Pairwise embedding -> attention pooling -> Table 1's hidden layers -> actor (81) and critic (1)."""

    crowd_size_free = True  # the policy wrapper need not check the number of humans
    pair_dim = T.ROBOT_DIM + T.HUMAN_DIM + 1  # robot state, one human, their distance

    def __init__(
        self,
        n_actions: int = 81,
        hidden_sizes: tuple[int, int] = (128, 256),
        embed_sizes: tuple[int, int] = (150, 100),
        attention_hidden: int = 100,
        feature_sizes: tuple[int, int] = (100, 50),
    ) -> None:
        super().__init__()
        self.embed = _mlp((self.pair_dim, *embed_sizes), last_relu=True)
        self.score = _mlp((2 * embed_sizes[-1], attention_hidden, 1), last_relu=False)
        self.feature = _mlp((embed_sizes[-1], *feature_sizes), last_relu=True)
        h1, h2 = hidden_sizes
        self.linear1 = nn.Linear(T.ROBOT_DIM + feature_sizes[-1], h1)
        self.linear2 = nn.Linear(h1, h2)
        self.critic = nn.Linear(h2, 1)
        self.actor = nn.Linear(h2, n_actions)
        self.n_actions = n_actions
        self.hidden_sizes = (h1, h2)
        self.embed_sizes = tuple(embed_sizes)
        self.attention_hidden = attention_hidden
        self.feature_sizes = tuple(feature_sizes)
        self.input_dim = None  # any 9 + 5N
        self.last_attention: torch.Tensor | None = None

    def architecture(self) -> dict:
        """What a checkpoint needs to rebuild the network."""
        return {
            "embed_sizes": list(self.embed_sizes),
            "attention_hidden": self.attention_hidden,
            "feature_sizes": list(self.feature_sizes),
        }

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Logits (B, 81) and values (B,) of flat joint states (B, 9 + 5N); N may be 0."""
        robot = x[:, : T.ROBOT_DIM]
        n = (x.shape[1] - T.ROBOT_DIM) // T.HUMAN_DIM
        if n == 0:
            pooled = x.new_zeros(x.shape[0], self.feature_sizes[-1])
            self.last_attention = x.new_zeros(x.shape[0], 0)
        else:
            humans = x[:, T.ROBOT_DIM :].reshape(x.shape[0], n, T.HUMAN_DIM)
            dist = torch.linalg.vector_norm(humans[..., T.H_PX : T.H_PY + 1], dim=-1, keepdim=True)
            pair = torch.cat([robot[:, None, :].expand(-1, n, -1), humans, dist], dim=-1)
            e = self.embed(pair)  # (B, N, E)
            valid = humans[..., T.H_RADIUS] >= 0  # padding rows (PAD_RADIUS) of a mixed-size minibatch
            if bool(valid.all()):
                crowd = e.mean(dim=1, keepdim=True).expand_as(e)
                alpha = torch.softmax(self.score(torch.cat([e, crowd], dim=-1)).squeeze(-1), dim=-1)  # (B, N)
            else:
                w = valid.to(e.dtype)[..., None]
                crowd = ((e * w).sum(dim=1, keepdim=True) / w.sum(dim=1, keepdim=True).clamp(min=1.0)).expand_as(e)
                score = self.score(torch.cat([e, crowd], dim=-1)).squeeze(-1).masked_fill(~valid, float("-inf"))
                alpha = torch.nan_to_num(torch.softmax(score, dim=-1))  # a row of padding only pools nothing
            pooled = (alpha[..., None] * self.feature(e)).sum(dim=1)
            self.last_attention = alpha.detach()
        z = torch.relu(self.linear2(torch.relu(self.linear1(torch.cat([robot, pooled], dim=-1)))))
        return self.actor(z), self.critic(z).squeeze(-1)

    def numpy_forward(self) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """A float32 numpy copy of :meth:`forward`: ``f(x) -> (logits, values, attention)``.

        At batch size 1 PyTorch's per-call overhead dominates a decision; trained
        weights do not change, so acting can run on a frozen copy.
        """

        def layers(seq: nn.Sequential) -> list[tuple[np.ndarray, np.ndarray, bool]]:
            mods = list(seq)
            out = []
            for i, m in enumerate(mods):
                if isinstance(m, nn.Linear):
                    relu = i + 1 < len(mods) and isinstance(mods[i + 1], nn.ReLU)
                    out.append((*numpy_linear(m), relu))
            return out

        def run(ls, h):
            for w, b, relu in ls:
                h = h @ w + b
                if relu:
                    h = np.maximum(h, 0.0)
            return h

        embed, score, feature = layers(self.embed), layers(self.score), layers(self.feature)
        head = [numpy_linear(m) for m in (self.linear1, self.linear2, self.actor, self.critic)]
        n_feat = self.feature_sizes[-1]

        def forward(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            x = np.asarray(x, dtype=np.float32)
            robot = x[:, : T.ROBOT_DIM]
            n = (x.shape[1] - T.ROBOT_DIM) // T.HUMAN_DIM
            if n == 0:
                pooled, alpha = np.zeros((x.shape[0], n_feat), np.float32), np.zeros((x.shape[0], 0), np.float32)
            else:
                humans = x[:, T.ROBOT_DIM :].reshape(x.shape[0], n, T.HUMAN_DIM)
                dist = np.sqrt((humans[..., T.H_PX : T.H_PY + 1] ** 2).sum(-1, keepdims=True))
                robots = np.broadcast_to(robot[:, None, :], (x.shape[0], n, T.ROBOT_DIM))
                pair = np.concatenate([robots, humans, dist], -1)
                e = run(embed, pair)
                valid = humans[..., T.H_RADIUS] >= 0
                if valid.all():
                    crowd = np.broadcast_to(e.mean(axis=1, keepdims=True), e.shape)
                else:
                    w = valid[..., None].astype(np.float32)
                    mean = (e * w).sum(axis=1, keepdims=True) / np.maximum(w.sum(axis=1, keepdims=True), 1.0)
                    crowd = np.broadcast_to(mean, e.shape)
                logit = run(score, np.concatenate([e, crowd], -1))[..., 0]
                logit = np.where(valid, logit, -np.inf)
                logit = logit - np.maximum(logit.max(axis=1, keepdims=True), -1e30)
                alpha = np.exp(logit)
                alpha /= np.maximum(alpha.sum(axis=1, keepdims=True), 1e-30)
                pooled = (alpha[..., None] * run(feature, e)).sum(axis=1)
            (w1, b1), (w2, b2), (wa, ba), (wc, bc) = head
            z = np.maximum(np.maximum(np.concatenate([robot, pooled], -1) @ w1 + b1, 0.0) @ w2 + b2, 0.0)
            return z @ wa + ba, (z @ wc + bc)[:, 0], alpha

        return forward
