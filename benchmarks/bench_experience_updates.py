"""Algorithm 3's per-experience updates (``--config paper``): the torch path against the numpy one.

Usage::

    python benchmarks/bench_experience_updates.py            # 7 repeats of 5 minibatches
    python benchmarks/bench_experience_updates.py --quick    # 2 repeats of 1 minibatch

Times ``A2CMPTrainer.optimise`` (one minibatch of L = 100, one update per experience) of
the paper preset's ablation on a replay memory of random experiences, once through
torch (forward, Eq. 26's loss, backward and Adam per experience) and once through
:mod:`crowdplan.training.experience_updates`. The repeats alternate between the two and
each figure is the best repeat, because the machine is shared. The last column checks
that both paths end at the same weights, to float32 rounding.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import copy  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from unittest import mock  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from crowdplan.config import load_config  # noqa: E402
from crowdplan.training import a2cmp as a2cmp_module  # noqa: E402
from crowdplan.training.a2cmp import A2CMPTrainer  # noqa: E402


def trainer(folder: str) -> A2CMPTrainer:
    """The paper preset's ablation with a memory of 5000 random experiences."""
    cfg = load_config("paper", overrides=["a2cmp.imitation=false"])
    t = A2CMPTrainer(cfg, folder, progress=False)
    rng = np.random.default_rng(0)
    n, d = 5000, t.width
    t.memory.push(
        state=rng.normal(size=(n, d)).astype(np.float32),
        action=rng.integers(0, t.actions.n, size=n),
        target=rng.normal(scale=0.3, size=n).astype(np.float32),
        behaviour_prob=rng.uniform(0.005, 0.05, size=n).astype(np.float32),
    )
    return t


def timed(t: A2CMPTrainer, minibatches: int, use_torch: bool) -> float:
    """Seconds per minibatch of ``t.optimise`` through one path."""
    patch = (
        mock.patch.object(a2cmp_module, "supported", lambda *_: False)
        if use_torch
        else mock.patch.object(a2cmp_module, "supported", a2cmp_module.supported)
    )
    with patch:
        t0 = time.perf_counter()
        for _ in range(minibatches):
            t.optimise()
        return (time.perf_counter() - t0) / minibatches


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--minibatches", type=int, default=5)
    p.add_argument("--quick", action="store_true", help="2 repeats of 1 minibatch")
    args = p.parse_args()
    repeats, minibatches = (2, 1) if args.quick else (args.repeats, args.minibatches)
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        fast, slow = trainer(f"{tmp}/a"), trainer(f"{tmp}/b")
        start_net, start_opt = copy.deepcopy(fast.learner.state_dict()), copy.deepcopy(fast.optimizer.state_dict())
        best = {"torch": float("inf"), "numpy": float("inf")}
        for _ in range(repeats):
            best["torch"] = min(best["torch"], timed(slow, minibatches, use_torch=True))
            best["numpy"] = min(best["numpy"], timed(fast, minibatches, use_torch=False))
        # the same minibatches from the same start, through each path once more
        for t in (fast, slow):
            t.learner.load_state_dict(start_net)
            t.optimizer.load_state_dict(start_opt)
            t.rng = np.random.default_rng(1)
        timed(slow, 1, use_torch=True)
        timed(fast, 1, use_torch=False)
        gap = max(
            float((p - q).detach().abs().max())
            for p, q in zip(fast.learner.parameters(), slow.learner.parameters(), strict=True)
        )
    print("| path | ms per minibatch of 100 updates | ms per update | speed-up |")
    print("|---|---|---|---|")
    for name in ("torch", "numpy"):
        ms = best[name] * 1e3
        print(f"| {name} | {ms:.1f} | {ms / 100:.3f} | {best['torch'] / best[name]:.1f}x |")
    print(f"\nlargest weight difference after one minibatch from the same start: {gap:.2e}")
    if gap > 1e-4:
        raise SystemExit(f"the two paths disagree by {gap:.2e}: the numpy updates no longer follow torch's")


if __name__ == "__main__":
    main()
