"""A2CMP's imitation epochs (Algorithm 3 line 2): the torch loop against the numpy steps.

Usage::

    python benchmarks/bench_imitation.py            # 5 repeats of one epoch over 10,000 samples
    python benchmarks/bench_imitation.py --quick    # 2 repeats over 1,000 samples

Times :func:`crowdplan.training.imitation.imitate_actor_critic` for one epoch of the default
config's imitation (Table 1's trunk, minibatches of ``a2cmp.batch_size``, the regret term at
``a2cmp.il_regret_coef``) on random samples, once through torch and once through
:mod:`crowdplan.training.imitation_steps`. The repeats alternate between the two and each
figure is the best repeat, because the machine is shared. The last line checks that both
paths end an epoch from the same start at the same weights, to float32 rounding.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import copy  # noqa: E402
import time  # noqa: E402
from unittest import mock  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from crowdplan.config import load_config  # noqa: E402
from crowdplan.policies.networks import ActorCritic  # noqa: E402
from crowdplan.training import imitation  # noqa: E402
from crowdplan.types import joint_state_dim  # noqa: E402


def epoch(net: ActorCritic, data: dict, ac, use_torch: bool) -> float:
    """Seconds of one imitation epoch through one path (the minibatch order is the same for both)."""
    supported = (lambda *_: False) if use_torch else imitation.supported
    with mock.patch.object(imitation, "supported", supported):
        t0 = time.perf_counter()
        imitation.imitate_actor_critic(
            net, data, 1, ac.il_lr, ac.batch_size, ac.critic_coef, np.random.default_rng(1), ac.il_regret_coef
        )
        return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--samples", type=int, default=10_000)
    p.add_argument("--quick", action="store_true", help="2 repeats over 1,000 samples")
    args = p.parse_args()
    repeats, n = (2, 1000) if args.quick else (args.repeats, args.samples)
    torch.set_num_threads(1)
    cfg = load_config()
    ac, k = cfg.a2cmp, 81
    rng = np.random.default_rng(0)
    d = joint_state_dim(cfg.sim.n_humans)
    data = {
        "state": rng.normal(size=(n, d)).astype(np.float32),
        "action": rng.integers(0, k, size=n),
        "value": rng.normal(scale=0.3, size=n).astype(np.float32),
        "regret": rng.exponential(0.02, size=(n, k)).astype(np.float32),
    }
    torch.manual_seed(0)
    start = ActorCritic(d, k, ac.hidden_sizes)
    best = {"torch": float("inf"), "numpy": float("inf")}
    for _ in range(repeats):
        for name in best:
            best[name] = min(best[name], epoch(copy.deepcopy(start), data, ac, use_torch=name == "torch"))
    a, b = copy.deepcopy(start), copy.deepcopy(start)
    epoch(a, data, ac, use_torch=True)
    epoch(b, data, ac, use_torch=False)
    gap = max(float((p - q).detach().abs().max()) for p, q in zip(a.parameters(), b.parameters(), strict=True))
    steps = -(-n // ac.batch_size)
    print(f"| path | s per epoch of {n} samples | ms per minibatch of {ac.batch_size} | speed-up |")
    print("|---|---|---|---|")
    for name in ("torch", "numpy"):
        print(f"| {name} | {best[name]:.3f} | {best[name] / steps * 1e3:.2f} | {best['torch'] / best[name]:.1f}x |")
    print(f"\nlargest weight difference after one epoch from the same start: {gap:.2e}")
    if gap > 1e-4:
        raise SystemExit(f"the two paths disagree by {gap:.2e}: the numpy steps no longer follow torch's")


if __name__ == "__main__":
    main()
