"""Wall time of one full run of the benchmark suite for one policy (the target: at most 10 minutes).

Usage::

    python benchmarks/bench_suite.py                          # DVL, the suite's case count, once
    python benchmarks/bench_suite.py --policy a2cmp_attention --repeats 3
    python benchmarks/bench_suite.py --episodes 2 --cells circle-orca-5-visible   # a smoke run

It runs what ``crowdplan benchmark`` runs (the same cells, test cases and batch) and
prints each cell's seconds and the total, the best of ``--repeats`` runs. The machine
is shared: say what ran beside when you quote a figure.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402

from crowdplan.config import load_config  # noqa: E402
from crowdplan.evaluation.benchmark import EPISODES, SUITE, run_benchmark, select_cells  # noqa: E402
from crowdplan.policies.registry import make_policy  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="dvl")
    parser.add_argument("--episodes", type=int, default=EPISODES, help=f"test cases per cell (default {EPISODES})")
    parser.add_argument(
        "--batch", type=int, default=10, help="episodes stepped at once (crowdplan benchmark's default)"
    )
    parser.add_argument("--cells", help="comma-separated subset (default: every cell)")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    base = load_config()

    def policy_for(cfg):
        policy = make_policy(args.policy, cfg)
        if hasattr(policy, "crowd"):
            policy.crowd = "nearest"
        return policy

    cells = select_cells(args.cells)
    runs = [run_benchmark(base, policy_for, cells, args.episodes, args.batch) for _ in range(args.repeats)]
    best = min(runs, key=lambda r: r["seconds"])
    print(f"{args.policy} on {SUITE}: {len(cells)} cells x {args.episodes} test cases, batch {args.batch}")
    print("| cell | seconds |")
    print("|---|---|")
    for cell, row in best["cells"].items():
        print(f"| {cell} | {row['seconds']:.1f} |")
    print(f"| total (best of {args.repeats}) | {best['seconds']:.1f} |")
    print(f"mean success {best['mean_success']:.3f}")


if __name__ == "__main__":
    main()
