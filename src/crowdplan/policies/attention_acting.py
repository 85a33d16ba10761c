"""SARL's value for acting: AttentionValue's function in fewer multiply-adds, in blocks, in reused memory.

A SARL decision reads 162 candidate states (81 actions, each mirrored) times N entities,
so the pair MLPs run on hundreds to tens of thousands of rows. Three things made the plain
forward slow, each measured (docs/speed.md, "SARL's acting forward"):

- the first layer of the pair embedding sees [robot, human], and the first score layer
  [embedding, crowd mean]; both are split, so the robot's and the crowd mean's products are
  made once per candidate instead of once per pair;
- the feature MLP's last layer is linear and the attention weights sum to one, so it runs
  after the pooling, on one row per candidate;
- fresh arrays of several hundred kB cost the kernel a page fault per 4 kB page (about 660
  a decision), as much as the arithmetic: the blocks run in buffers kept per thread, sized
  for a block of ``PAIR_ROWS`` pair rows, which also keeps them in cache.

Only the order of float32 sums differs from ``AttentionValue._forward``, which training uses
for its gradients: values agree to about 3e-7 relative (tested).
"""

from __future__ import annotations

import threading

import numpy as np

from crowdplan.policies.features import HUMAN_FEATURES

PAIR_ROWS = 2048  # pair rows per block (about the fastest of 256-4096 measured, docs/speed.md)
_RADIUS = HUMAN_FEATURES.index("radius")
_LOCAL = threading.local()  # one set of buffers per thread: a policy may act from several


def _buffer(name: str, rows: int, cols: int) -> np.ndarray:
    """A (rows, cols) float32 view of this thread's buffer ``name``, grown when too small."""
    store = getattr(_LOCAL, "buffers", None)
    if store is None:
        store = _LOCAL.buffers = {}
    buf = store.get(name)
    if buf is None or buf.size < rows * cols:
        buf = store[name] = np.empty(rows * cols, np.float32)
    return buf[: rows * cols].reshape(rows, cols)


def _layer(name: str, h: np.ndarray, w: np.ndarray, b: np.ndarray | None, relu: bool) -> np.ndarray:
    out = np.matmul(h, w, out=_buffer(name, h.shape[0], w.shape[1]))
    if b is not None:
        out += b
    if relu:
        np.maximum(out, 0.0, out=out)
    return out


def _stack(tag: str, weights: list, biases: list, h: np.ndarray, start: int, stop: int, last_relu: bool) -> np.ndarray:
    """Layers ``start:stop`` of a ReLU stack (ReLU after each but the stack's last, unless ``last_relu``)."""
    last = len(weights) - 1
    for i in range(start, stop):
        h = _layer(f"{tag}{i}", h, weights[i], biases[i], i < last or last_relu)
    return h


def _block(layers: dict, x: np.ndarray, n_self: int, n_human: int) -> tuple[np.ndarray, np.ndarray]:
    """Values (C,) and attention (C, N) of a block of C states with N >= 1 entity rows each."""
    c, n = x.shape[0], (x.shape[1] - n_self) // n_human
    (ew, eb), (sw, sb), (fw, fb) = layers["embed"], layers["score"], layers["feature"]
    robot, humans = x[:, :n_self], x[:, n_self:].reshape(c, n, n_human)
    # embed: [robot, human] W = robot W_r (per candidate) + human W_h (per pair)
    r0 = _layer("r0", robot, ew[0][:n_self], eb[0], False)
    h = _layer("e0", humans.reshape(c * n, n_human), ew[0][n_self:], None, False)
    h.reshape(c, n, -1)[...] += r0[:, None]
    np.maximum(h, 0.0, out=h)
    e = _stack("e", ew, eb, h, 1, len(ew), True)  # the embedding's last ReLU is CrowdNav's
    e3 = e.reshape(c, n, -1)
    valid = humans[..., _RADIUS] >= 0  # rows of negative radius are no one
    everyone = bool(valid.all())
    mean = _buffer("mean", c, e.shape[1])
    if everyone:
        e3.sum(axis=1, out=mean)
        mean /= np.float32(n)
    else:
        w = valid[..., None].astype(np.float32)
        np.sum(e3 * w, axis=1, out=mean)
        mean /= np.maximum(w.sum(axis=1), 1.0)
    # score: [e, mean] S = e S_e (per pair) + mean S_m (per candidate)
    dim = e.shape[1]
    crowd = _layer("s_mean", mean, sw[0][dim:], sb[0], False)
    s = _layer("s0", e, sw[0][:dim], None, False)
    s.reshape(c, n, -1)[...] += crowd[:, None]
    if len(sw) > 1:
        np.maximum(s, 0.0, out=s)
    logit = _stack("s", sw, sb, s, 1, len(sw), False).reshape(c, n)
    if everyone:
        alpha = np.exp(logit - logit.max(axis=1, keepdims=True))
        alpha /= alpha.sum(axis=1, keepdims=True)
    else:  # a state of no one pools nothing
        masked = np.where(valid, logit, -np.inf)
        alpha = np.exp(masked - np.maximum(masked.max(axis=1, keepdims=True), -1e30))
        alpha /= np.maximum(alpha.sum(axis=1, keepdims=True), 1e-30)
    # feature: sum_j alpha_j (f_j W + b) = (sum_j alpha_j f_j) W + b sum_j alpha_j
    f = _stack("f", fw, fb, e, 0, len(fw) - 1, False)
    f3 = f.reshape(c, n, -1)
    f3 *= alpha[..., None]
    pooled_in = f3.sum(axis=1, out=_buffer("pool_in", c, f.shape[1]))
    pooled = _layer("pool", pooled_in, fw[-1], None, False)
    pooled += fb[-1] * alpha.sum(axis=1, keepdims=True)
    return _values(layers, robot, pooled), alpha


def _values(layers: dict, robot: np.ndarray, pooled: np.ndarray | None) -> np.ndarray:
    """The value MLP on [robot values, pooled feature] (zero pooled feature for no one)."""
    vw, vb = layers["value"]
    n_self = robot.shape[1]
    vin = _buffer("v_in", robot.shape[0], vw[0].shape[0])
    vin[:, :n_self] = robot
    if pooled is None:
        vin[:, n_self:] = 0.0
    else:
        vin[:, n_self:] = pooled
    return _stack("v", vw, vb, vin, 0, len(vw), False)[:, 0]


def acting_values(layers: dict, x: np.ndarray, n_self: int, n_human: int) -> tuple[np.ndarray, np.ndarray]:
    """Values (B,) and attention weights (B, N) of states (B, n_self + n_human N), in blocks."""
    b, n = x.shape[0], (x.shape[1] - n_self) // n_human
    out, alpha = np.empty(b, np.float32), np.empty((b, n), np.float32)
    step = max(1, PAIR_ROWS // max(n, 1))
    for start in range(0, b, step):
        part = x[start : start + step]
        if n == 0:
            out[start : start + step] = _values(layers, part[:, :n_self], None)
        else:
            out[start : start + step], alpha[start : start + step] = _block(layers, part, n_self, n_human)
    return out, alpha
