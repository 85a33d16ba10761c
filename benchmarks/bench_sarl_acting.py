"""SARL's acting forward (policies/attention_acting.py) against its training forward, the one acting used before.

Run: .venv/bin/python benchmarks/bench_sarl_acting.py [--repeats 9] [--calls 60]

One table: for batches of candidate states of the sizes SARL meets (one decision of 5
humans is 162 states x 5; the benchmark suite steps 10 episodes at once among up to 20
humans and obstacle entities), the best of ``--repeats`` calls of each forward with the
shipped SARL's weights, the page faults of one call, and the largest relative difference
of the values. The last rows time whole decisions (``policy.act`` at batch 1 on test-case
states, as benchmarks/bench_policies.py) with the value read by each forward. The machine is
shared: say what ran beside when you quote a figure.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_policies import _states  # noqa: E402

SHAPES = ((162, 5, 0), (162, 8, 3), (1620, 12, 0), (1620, 20, 4))  # states, entity rows, rows of no one


def _best(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _faults(fn) -> int:
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    fn()
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before


def _inputs(b: int, n: int, absent: int, rng: np.random.Generator) -> np.ndarray:
    from crowdplan.policies.attention_value import N_HUMAN, N_SELF
    from crowdplan.policies.features import HUMAN_FEATURES

    x = rng.standard_normal((b, N_SELF + N_HUMAN * n)).astype(np.float32)
    radius = x[:, N_SELF:].reshape(b, n, N_HUMAN)[..., HUMAN_FEATURES.index("radius")]
    np.abs(radius, out=radius)
    if absent:
        radius[:, n - absent :] = -1.0
    return x


def _training_call(net, x: np.ndarray) -> np.ndarray:
    """What ``AttentionValue.__call__`` computed before the acting forward: the training forward."""
    x = np.asarray(x, dtype=np.float32)
    v, cache = net._forward(x.reshape(-1, x.shape[-1]))
    alpha = cache.get("alpha", np.zeros((len(v), 0), np.float32))
    net.last_attention = alpha.reshape(*x.shape[:-1], -1)
    return v.reshape(x.shape[:-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9, help="calls of each forward")
    ap.add_argument("--calls", type=int, default=60, help="calls of each decision")
    args = ap.parse_args()

    from crowdplan.config import load_config
    from crowdplan.policies.attention_value import AttentionValue
    from crowdplan.policies.base import Observation
    from crowdplan.policies.registry import make_policy
    from crowdplan.training.common import setup_threads

    setup_threads(0)
    cfg = load_config()
    policy = make_policy("sarl", cfg)
    net = policy.value_net
    rng = np.random.default_rng(0)
    print(f"SARL value forwards, shipped weights, best of {args.repeats} calls")
    print("| states x entities (no one) | training fwd ms | faults | acting ms | faults | speed-up | max rel. diff |")
    print("|---|---|---|---|---|---|---|")
    for b, n, absent in SHAPES:
        x = _inputs(b, n, absent, rng)
        old, new = (lambda x=x: net._forward(x)), (lambda x=x: net(x))
        t_old, t_new = _best(old, args.repeats), _best(new, args.repeats)
        ref = net._forward(x)[0]
        diff = float(np.abs(net(x) - ref).max() / np.abs(ref).max())
        print(
            f"| {b} x {n} ({absent}) | {t_old * 1e3:.2f} | {_faults(old)} | {t_new * 1e3:.2f} | {_faults(new)} "
            f"| {t_old / t_new:.2f}x | {diff:.1e} |"
        )

    states = _states(cfg, 2)[::8]
    dt = cfg.sim.time_step_s

    def decision_ms() -> float:
        per_state = []
        for robot, humans in states:
            obs = Observation(robot, humans, dt)
            per_state.append(_best(lambda obs=obs: policy.act(obs), args.calls))
        return float(np.median(per_state)) * 1e3

    new_ms = decision_ms()
    acting = AttentionValue.__call__
    AttentionValue.__call__ = _training_call
    try:
        old_ms = decision_ms()
    finally:
        AttentionValue.__call__ = acting
    print(f"\nSARL decision, batch 1: the median over {len(states)} test-case states of the best of {args.calls} calls")
    print(f"training forward: {old_ms:.3f} ms; acting forward: {new_ms:.3f} ms ({old_ms / new_ms:.2f}x)")


if __name__ == "__main__":
    main()
