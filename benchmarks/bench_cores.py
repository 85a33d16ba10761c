"""How much work two single-threaded processes get done side by side, against one alone.

Usage::

    python benchmarks/bench_cores.py [--seconds 5] [--repeats 3]

A sweep on W workers can finish in 1/W of the serial time only if W single-threaded
processes each run as fast side by side as one runs alone. On a virtual machine the
cores may be hyperthreads of one physical core, or share caches and memory bandwidth,
and then they do not. Three workloads, each a fixed number of iterations timed alone
and then as two processes started together:

- ``python``: an integer loop in the interpreter (no memory traffic);
- ``matmul``: DVL-sized float32 products, a (100, 150) by (150, 100) matrix, as a DVL SGD step does;
- ``dvl step``: one SGD step of DVL's ensemble of three (5 humans), each member on its own minibatch of 100.

Reported: seconds alone, seconds of the slower of the pair, and the slowdown (pair /
alone; 1.00 means the two cores are independent). Each figure is the best of
``--repeats``. Run it on an otherwise idle machine, and print the load beside it.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time


def _limit_threads() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"


def python_loop(n: int) -> None:
    x = 0
    for i in range(n):
        x = (x + i * i) % 1_000_003


def matmul(n: int) -> None:
    import numpy as np

    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((100, 150), dtype=np.float32), rng.standard_normal((150, 100), dtype=np.float32)
    for _ in range(n):
        a[0, 0] = (a @ b)[0, 0] * 1e-9


def dvl_step(n: int) -> None:
    import numpy as np

    from crowdplan.policies.ensemble_value import EnsembleMLP
    from crowdplan.policies.features import value_input_dim

    rng = np.random.default_rng(0)
    d = value_input_dim(5)
    net = EnsembleMLP(d, (150, 100, 100), 3, np.random.default_rng(2))
    x = rng.normal(size=(3, 100, d)).astype(np.float32)
    y = rng.normal(size=(3, 100)).astype(np.float32) * 0.1
    for _ in range(n):
        net.sgd_mse_step(x, y, 0.001, 0.9)


WORKLOADS = {"python": (python_loop, 3_000_000), "matmul": (matmul, 20_000), "dvl step": (dvl_step, 3_000)}


def _timed(name: str, scale: float, start, out) -> None:
    _limit_threads()
    fn, n = WORKLOADS[name]
    fn(max(1, n // 100))  # warm up imports and caches
    start.wait()
    t0 = time.perf_counter()
    fn(int(n * scale))
    out.put(time.perf_counter() - t0)


def run(name: str, procs: int, scale: float) -> float:
    """Seconds of the slowest of ``procs`` processes started together on the same work."""
    ctx = mp.get_context("spawn")
    start, out = ctx.Barrier(procs), ctx.Queue()
    ps = [ctx.Process(target=_timed, args=(name, scale, start, out)) for _ in range(procs)]
    for p in ps:
        p.start()
    times = [out.get() for _ in ps]
    for p in ps:
        p.join()
    return max(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="about how long one run alone takes (default 5)")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each; the best is reported (default 3)")
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}, load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print("| workload | alone (s) | two side by side (s) | slowdown |")
    print("|---|---|---|---|")
    for name in WORKLOADS:
        probe = run(name, 1, 0.2)
        scale = 0.2 * args.seconds / max(probe, 1e-6)
        alone = min(run(name, 1, scale) for _ in range(args.repeats))
        pair = min(run(name, 2, scale) for _ in range(args.repeats))
        print(f"| {name} | {alone:.2f} | {pair:.2f} | {pair / alone:.2f} |", flush=True)
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
