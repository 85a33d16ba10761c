"""DVL's SGD step with subnormal momentum: the CPU's flush-to-zero off against on.

Usage::

    python benchmarks/bench_denormals.py                  # default and paper DVL networks, 9 repeats
    python benchmarks/bench_denormals.py --run RUN_DIR    # also the state of a DVL run's last checkpoint
    python benchmarks/bench_denormals.py --quick          # 2 repeats, small shares only

A hidden unit that is off for every row has zero gradients, so its weights' momentum
shrinks by 0.9 a step until it sticks at 4 * 2**-149, a subnormal float
(:func:`crowdplan.training.common.flushing_denormals`). Each row kills a share of the
hidden units (a bias of -1000) and puts their momentum at that value, then times
``sgd_mse_step`` on a minibatch of 100 with the flags off and on, alternating, best
repeat of each (the machine is shared). ``--run`` times the real network and momentum
of a run folder instead, with no units killed. The last column checks that both give
the same weights.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from crowdplan.config import load_config  # noqa: E402
from crowdplan.policies.features import value_input_dim  # noqa: E402
from crowdplan.policies.loading import build_value_net  # noqa: E402
from crowdplan.training.common import flushing_denormals  # noqa: E402

STUCK = np.float32(6e-45)  # 4 * 2**-149: times 0.9 it rounds back to itself
STEPS = 20


def network(preset: str | None, dead_share: float, rng: np.random.Generator):
    """The DVL value network of a preset with ``dead_share`` of each hidden layer's units off, and its momentum."""
    cfg = load_config(preset)
    net = build_value_net(cfg.dvl, value_input_dim(cfg.sim.n_humans), rng)
    x = rng.normal(size=(100, net.input_dim)).astype(np.float32)
    y = rng.normal(scale=0.3, size=100).astype(np.float32)
    for b in net.biases[:-1]:
        n = b.shape[-1]
        b[..., rng.permutation(n)[: int(round(dead_share * n))]] = -1e3
    net.sgd_mse_step(x, y, 1e-9, 0.9)  # builds the momentum
    for m, g in zip(net._momentum, net._mse_grads(x, y)[1], strict=True):
        m[g == 0] = STUCK
    return net, x, y


def from_run(run_dir: str, rng: np.random.Generator):
    """The network and momentum of a DVL run's last checkpoint, and a random minibatch of its width."""
    from crowdplan.config.legacy import load_stored_config
    from crowdplan.training import checkpoint as ckpt

    cfg = load_stored_config(f"{run_dir}/config.toml")
    tensors, _ = ckpt.load_checkpoint(f"{run_dir}/checkpoints/last.safetensors", kind="dvl")
    net = build_value_net(cfg.dvl, value_input_dim(cfg.sim.n_humans), rng)

    def part(prefix: str) -> dict:
        return {k: v.numpy() for k, v in ckpt.unprefixed(prefix, tensors).items()}

    net.load_state_dict(part("model."), part("optim."))
    if net._momentum is None:
        raise SystemExit(f"{run_dir!r}: its last checkpoint has no optimiser state (saved right after imitation?)")
    x = rng.normal(size=(100, net.input_dim)).astype(np.float32)
    return net, x, rng.normal(scale=0.3, size=100).astype(np.float32)


def timed(net, x, y, flush: bool) -> float:
    """Milliseconds per step; lr 1e-9 keeps the weights (and so the dead units) where they are."""
    t0 = time.perf_counter()
    if flush:
        with flushing_denormals():
            for _ in range(STEPS):
                net.sgd_mse_step(x, y, 1e-9, 0.9)
    else:
        for _ in range(STEPS):
            net.sgd_mse_step(x, y, 1e-9, 0.9)
    return (time.perf_counter() - t0) / STEPS * 1e3


def row(label: str, make, repeats: int) -> str:
    off, on = make(), make()
    share = sum(int(((m != 0) & (np.abs(m) < np.finfo(np.float32).tiny)).sum()) for m in off[0]._momentum)
    share /= sum(m.size for m in off[0]._momentum)
    best = {False: float("inf"), True: float("inf")}
    for _ in range(repeats):
        best[False] = min(best[False], timed(*off, flush=False))
        best[True] = min(best[True], timed(*on, flush=True))
    same = all(np.array_equal(p, q) for p, q in zip(off[0].parameters(), on[0].parameters(), strict=True))
    return (
        f"| {label} | {share:.1%} | {best[False]:.3f} | {best[True]:.3f} | {best[False] / best[True]:.2f}x | "
        f"{'yes' if same else 'NO'} |"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=9)
    p.add_argument("--run", action="append", default=[], help="a DVL run folder (repeatable)")
    p.add_argument("--quick", action="store_true", help="2 repeats, two rows")
    args = p.parse_args()
    repeats = 2 if args.quick else args.repeats
    shares = (0.0, 0.1) if args.quick else (0.0, 0.05, 0.1, 0.2)
    print("| network | momentum entries subnormal | ms per step, flags off | flags on | speed-up | same weights |")
    print("|---|---|---|---|---|---|")
    for preset, name in ((None, "default DVL (ensemble of 3)"), ("paper", "paper DVL (one MLP)")):
        for share in shares:
            label = f"{name}, {share:.0%} of hidden units killed"
            make = lambda preset=preset, share=share: network(preset, share, np.random.default_rng(0))  # noqa: E731
            print(row(label, make, repeats), flush=True)
    for run in args.run:
        print(row(f"run {run}", lambda run=run: from_run(run, np.random.default_rng(0)), repeats), flush=True)


if __name__ == "__main__":
    main()
