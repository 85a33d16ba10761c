"""SARL's value network (Chen et al., ICRA 2019) in numpy, for deep V-learning with attention.

Input is DVL's rotated state (:func:`crowdplan.policies.features.value_features`):
6 robot values, then 7 per human. Each robot-human pair (6 + 7 = 13 values,
CrowdNav's rotated joint state) is embedded by a shared MLP (150-100, ReLU); a
feature MLP (100-50) of each embedding is pooled with softmax attention, whose
scores come from an MLP (100-100-1) on [embedding, mean embedding of the crowd];
the value MLP (150-100-100-1) reads [robot values, pooled feature]. These are
CrowdNav's SARL sizes. One set of weights serves any number of humans.

Gradients are written by hand, like :class:`crowdplan.policies.mlp.MLP`, because
DVL takes about a million small SGD steps and PyTorch's per-step overhead would
dominate; a test checks them against autograd.
"""

from __future__ import annotations

import numpy as np

from crowdplan.policies.attention_acting import acting_values
from crowdplan.policies.features import HUMAN_FEATURES, SELF_FEATURES
from crowdplan.policies.mlp import NumpyRegressor, dense_backward, dense_forward, init_dense

N_SELF, N_HUMAN = len(SELF_FEATURES), len(HUMAN_FEATURES)
STACKS = ("embed", "score", "feature", "value")  # parameter order
LAST_RELU = {"embed": True, "score": False, "feature": False, "value": False}  # as CrowdNav's SARL


class AttentionValue(NumpyRegressor):
    """V(s) with attention pooling over humans; inputs (..., 6 + 7N) for any N >= 0."""

    crowd_size_free = True
    input_dim = None  # any 6 + 7N

    def __init__(
        self,
        rng: np.random.Generator,
        embed_sizes: tuple[int, int] = (150, 100),
        score_sizes: tuple[int, int] = (100, 100),
        feature_sizes: tuple[int, int] = (100, 50),
        value_sizes: tuple[int, ...] = (150, 100, 100),
    ) -> None:
        e, f = embed_sizes[-1], feature_sizes[-1]
        sizes = {
            "embed": [N_SELF + N_HUMAN, *embed_sizes],
            "score": [2 * e, *score_sizes, 1],
            "feature": [e, *feature_sizes],
            "value": [N_SELF + f, *value_sizes, 1],
        }
        self.layers = {k: init_dense(sizes[k], rng) for k in STACKS}
        self.sizes = {k: tuple(v[1:]) for k, v in sizes.items()}
        self.hidden_sizes = tuple(value_sizes)
        self.last_attention: np.ndarray | None = None
        self._momentum = None

    def architecture(self) -> dict:
        """What a checkpoint needs to rebuild the network."""
        s = self.sizes
        return {
            "embed_sizes": list(s["embed"]),
            "score_sizes": list(s["score"][:-1]),
            "feature_sizes": list(s["feature"]),
            "value_sizes": list(s["value"][:-1]),
        }

    # -- forward -----------------------------------------------------------------------------
    def _forward(self, x: np.ndarray) -> tuple[np.ndarray, dict]:
        """The training forward: values and every activation the gradients need."""
        x = np.asarray(x, dtype=np.float32)
        b, n = x.shape[0], (x.shape[1] - N_SELF) // N_HUMAN
        robot = x[:, :N_SELF]
        cache: dict = {"n": n}
        n_feat = self.sizes["feature"][-1]
        if n == 0:
            pooled = np.zeros((b, n_feat), np.float32)
        else:
            humans = x[:, N_SELF:].reshape(b, n, N_HUMAN)
            pair = np.concatenate([np.broadcast_to(robot[:, None], (b, n, N_SELF)), humans], -1).reshape(b * n, -1)
            e, cache["embed"] = dense_forward(*self.layers["embed"], pair, LAST_RELU["embed"])
            e3 = e.reshape(b, n, -1)
            valid = humans[..., HUMAN_FEATURES.index("radius")] >= 0  # rows of negative radius are no one
            if valid.all():
                crowd = np.broadcast_to(e3.mean(axis=1, keepdims=True), e3.shape)
            else:
                w = cache["valid"] = valid[..., None].astype(np.float32)
                mean = (e3 * w).sum(axis=1, keepdims=True) / np.maximum(w.sum(axis=1, keepdims=True), 1.0)
                crowd = np.broadcast_to(mean, e3.shape)
            score_in = np.concatenate([e3, crowd], -1).reshape(b * n, -1)
            logit, cache["score"] = dense_forward(*self.layers["score"], score_in, LAST_RELU["score"])
            logit = logit.reshape(b, n)
            if valid.all():
                logit = logit - logit.max(axis=1, keepdims=True)
                alpha = np.exp(logit)
                alpha /= alpha.sum(axis=1, keepdims=True)
            else:  # a state of no one pools nothing
                logit = np.where(valid, logit, -np.inf)
                alpha = np.exp(logit - np.maximum(logit.max(axis=1, keepdims=True), -1e30))
                alpha /= np.maximum(alpha.sum(axis=1, keepdims=True), 1e-30)
            feat, cache["feature"] = dense_forward(*self.layers["feature"], e, LAST_RELU["feature"])
            feat = feat.reshape(b, n, -1)
            pooled = (alpha[..., None] * feat).sum(axis=1)
            cache["alpha"], cache["feat"] = alpha, feat
        v, cache["value"] = dense_forward(*self.layers["value"], np.concatenate([robot, pooled], -1), False)
        return v[:, 0], cache

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """V of states (..., 6 + 7N): the acting path (policies/attention_acting.py), not the training one."""
        x = np.asarray(x, dtype=np.float32)
        shape = x.shape[:-1]
        v, alpha = acting_values(self.layers, x.reshape(-1, x.shape[-1]), N_SELF, N_HUMAN)
        self.last_attention = alpha.reshape(*shape, -1)
        return v.reshape(shape)

    # -- gradients ---------------------------------------------------------------------------
    def _mse_grads(self, x: np.ndarray, target: np.ndarray) -> tuple[float, list[np.ndarray]]:
        v, c = self._forward(x)
        err = v - target.astype(np.float32)
        b, n = err.shape[0], c["n"]
        grads = {}
        grads["value"], d_in = dense_backward(self.layers["value"][0], c["value"], (2.0 / b) * err[:, None], False)
        if n == 0:
            for k in ("embed", "score", "feature"):
                grads[k] = [np.zeros_like(p) for pair in zip(*self.layers[k], strict=True) for p in pair]
        else:
            d_pooled = d_in[:, N_SELF:]  # (B, F)
            alpha, feat = c["alpha"], c["feat"]
            d_feat = alpha[..., None] * d_pooled[:, None, :]  # (B, N, F)
            d_alpha = (feat * d_pooled[:, None, :]).sum(-1)  # (B, N)
            d_logit = alpha * (d_alpha - (alpha * d_alpha).sum(axis=1, keepdims=True))  # softmax backward
            grads["score"], d_score_in = dense_backward(
                self.layers["score"][0], c["score"], d_logit.reshape(b * n, 1), LAST_RELU["score"]
            )
            d_score_in = d_score_in.reshape(b, n, -1)
            e_dim = self.sizes["embed"][-1]
            if "valid" in c:  # the crowd mean is over the rows of someone
                w = c["valid"]
                share = w * d_score_in[..., e_dim:].sum(axis=1, keepdims=True) / np.maximum(w.sum(1, keepdims=True), 1)
                d_e = d_score_in[..., :e_dim] + share
            else:
                d_e = d_score_in[..., :e_dim] + d_score_in[..., e_dim:].sum(axis=1, keepdims=True) / n  # mean's share
            grads["feature"], d_e_feat = dense_backward(
                self.layers["feature"][0], c["feature"], d_feat.reshape(b * n, -1), LAST_RELU["feature"]
            )
            d_e = d_e.reshape(b * n, -1) + d_e_feat
            grads["embed"], _ = dense_backward(self.layers["embed"][0], c["embed"], d_e, LAST_RELU["embed"])
        return float(np.mean(err * err)), [g for k in STACKS for g in grads[k]]

    # -- parameters --------------------------------------------------------------------------
    def parameters(self) -> list[np.ndarray]:
        return [p for k in STACKS for pair in zip(*self.layers[k], strict=True) for p in pair]

    def state_dict(self) -> dict[str, np.ndarray]:
        out = {}
        for k in STACKS:
            for i, (w, b) in enumerate(zip(*self.layers[k], strict=True)):
                out[f"{k}{i}.weight"], out[f"{k}{i}.bias"] = w, b
        return out

    def _load_params(self, state: dict[str, np.ndarray]) -> None:
        for k in STACKS:
            ws, bs = self.layers[k]
            for i in range(len(ws)):
                w, b = np.asarray(state[f"{k}{i}.weight"]), np.asarray(state[f"{k}{i}.bias"])
                if w.shape != ws[i].shape or b.shape != bs[i].shape:
                    raise KeyError(f"{k}{i} has shape {w.shape}, expected {ws[i].shape}")
                ws[i], bs[i] = w.astype(np.float32).copy(), b.astype(np.float32).copy()


def pad_value_rows(x: np.ndarray, width: int) -> np.ndarray:
    """Value features (..., 6 + 7N) padded to ``width`` values with rows of no one (negative radius).

    :class:`AttentionValue` leaves such rows out of the crowd mean and the attention, so a
    padded state has the value of the unpadded one; minibatches of mixed crowd sizes stack.
    """
    missing = width - x.shape[-1]
    if missing < 0 or missing % N_HUMAN:
        raise ValueError(f"cannot pad value features of {x.shape[-1]} values to {width}")
    if not missing:
        return x
    pad = np.zeros((*x.shape[:-1], missing // N_HUMAN, N_HUMAN), dtype=x.dtype)
    pad[..., HUMAN_FEATURES.index("radius")] = -1.0
    return np.concatenate([x, pad.reshape(*x.shape[:-1], missing)], axis=-1)
