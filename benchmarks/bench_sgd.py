"""One DVL SGD step: the numpy networks with hand-written backprop against the same maths in torch.

Run: .venv/bin/python benchmarks/bench_sgd.py [--repeats 7] [--steps 200]

Each row times one step of MSE regression with SGD and momentum 0.9 on a minibatch of
100 value features (5 humans), as DVL's RL phase takes about a million of them: CADRL's
MLP (150-100-100), the ensemble of three (each member on its own minibatch, as DVL
trains it) and SARL's attention value. The torch networks start from the numpy weights,
and the first step's losses are checked to agree before anything is timed. Single-threaded,
as training runs (``training/common.py: setup_threads``). Reported: the best of
``--repeats`` runs of ``--steps`` steps, in ms per step.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from torch import nn

BATCH, HUMANS = 100, 5


def dense(weights: list[np.ndarray], biases: list[np.ndarray], last_relu: bool) -> nn.Sequential:
    """A torch ReLU stack holding copies of numpy (fan_in, fan_out) weights."""
    layers: list[nn.Module] = []
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        lin = nn.Linear(*w.shape)
        with torch.no_grad():
            lin.weight.copy_(torch.from_numpy(w.T.copy()))
            lin.bias.copy_(torch.from_numpy(b.copy()))
        layers.append(lin)
        if i < len(weights) - 1 or last_relu:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class TorchAttentionValue(nn.Module):
    """SARL's value network in torch, the forward of :class:`crowdplan.policies.attention_value.AttentionValue`."""

    def __init__(self, numpy_net) -> None:
        from crowdplan.policies.attention_value import LAST_RELU

        super().__init__()
        self.stacks = nn.ModuleDict({k: dense(*numpy_net.layers[k], LAST_RELU[k]) for k in numpy_net.layers})

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        from crowdplan.policies.attention_value import N_HUMAN, N_SELF

        b, n = x.shape[0], (x.shape[1] - N_SELF) // N_HUMAN
        robot, humans = x[:, :N_SELF], x[:, N_SELF:].reshape(b, n, N_HUMAN)
        e = self.stacks["embed"](torch.cat([robot[:, None].expand(b, n, N_SELF), humans], -1))
        crowd = e.mean(dim=1, keepdim=True).expand_as(e)
        alpha = torch.softmax(self.stacks["score"](torch.cat([e, crowd], -1)).squeeze(-1), dim=1)
        pooled = (alpha[..., None] * self.stacks["feature"](e)).sum(dim=1)
        return self.stacks["value"](torch.cat([robot, pooled], -1)).squeeze(-1)


def _best(step, steps: int, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            step()
        best = min(best, (time.perf_counter() - t0) / steps)
    return best * 1e3


def bench(name: str, numpy_net, torch_nets: list[nn.Module], x: np.ndarray, y: np.ndarray, steps, repeats):
    """Time ``numpy_net.sgd_mse_step`` against torch: one SGD over all members, member k on batch k."""
    lr, momentum = 0.001, 0.9
    xt, yt = torch.from_numpy(x), torch.from_numpy(y)
    opt = torch.optim.SGD([p for n in torch_nets for p in n.parameters()], lr=lr, momentum=momentum)
    k = len(torch_nets)

    def torch_step() -> float:
        # The sum of the members' mean losses: each member steps as it would alone (EnsembleMLP's rule).
        loss = sum(
            nn.functional.mse_loss(net(xt[m] if k > 1 else xt).reshape(-1), yt[m] if k > 1 else yt)
            for m, net in enumerate(torch_nets)
        )
        opt.zero_grad()
        loss.backward()
        opt.step()
        return float(loss.detach()) / k

    ours = numpy_net.sgd_mse_step(x, y, lr, momentum)
    theirs = torch_step()
    assert abs(ours - theirs) < 1e-4 * max(1.0, abs(ours)), f"{name}: numpy loss {ours} != torch loss {theirs}"
    t_np = _best(lambda: numpy_net.sgd_mse_step(x, y, lr, momentum), steps, repeats)
    t_torch = _best(torch_step, steps, repeats)
    return name, t_np, t_torch


def main() -> None:
    from threadpoolctl import threadpool_limits

    from crowdplan.policies.attention_value import AttentionValue
    from crowdplan.policies.ensemble_value import EnsembleMLP
    from crowdplan.policies.features import value_input_dim
    from crowdplan.policies.mlp import MLP

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--steps", type=int, default=200)
    args = ap.parse_args()
    threadpool_limits(1)
    torch.set_num_threads(1)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    d = value_input_dim(HUMANS)
    x = rng.normal(size=(BATCH, d)).astype(np.float32)
    y = rng.normal(size=BATCH).astype(np.float32) * 0.1
    xk = rng.normal(size=(3, BATCH, d)).astype(np.float32)
    yk = rng.normal(size=(3, BATCH)).astype(np.float32) * 0.1

    mlp = MLP(d, (150, 100, 100), np.random.default_rng(1))
    ens = EnsembleMLP(d, (150, 100, 100), 3, np.random.default_rng(2))
    members = [dense([w[m] for w in ens.weights], [b[m] for b in ens.biases], False) for m in range(3)]
    sarl = AttentionValue(np.random.default_rng(3))
    rows = [
        bench(
            "MLP 150-100-100 (dvl.ensemble = 1)",
            mlp,
            [dense(mlp.weights, mlp.biases, False)],
            x,
            y,
            args.steps,
            args.repeats,
        ),
        bench("ensemble of 3 MLPs (default)", ens, members, xk, yk, args.steps, args.repeats),
        bench("SARL attention value", sarl, [TorchAttentionValue(sarl)], x, y, max(args.steps // 4, 1), args.repeats),
    ]
    print(f"one SGD step (momentum 0.9), minibatch {BATCH}, {HUMANS} humans; best of {args.repeats}, 1 thread")
    print("| network | numpy ms/step | torch ms/step | torch / numpy |\n|---|---|---|---|")
    for name, t_np, t_torch in rows:
        print(f"| {name} | {t_np:.3f} | {t_torch:.3f} | {t_torch / t_np:.2f}x |")


if __name__ == "__main__":
    main()
