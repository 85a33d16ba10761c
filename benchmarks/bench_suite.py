"""Wall time of one full run of the benchmark suite for one policy (the target: at most 10 minutes).

Usage::

    python benchmarks/bench_suite.py                          # DVL, the suite's case count, once
    python benchmarks/bench_suite.py --policy a2cmp_attention --repeats 3
    python benchmarks/bench_suite.py --episodes 2 --cells circle-orca-5-visible   # a smoke run
    python benchmarks/bench_suite.py --policy sarl_robust --shield --workers 1,2    # one process against two

It runs what ``crowdplan benchmark`` runs (the same cells, test cases and batch) and
prints each cell's seconds and the total, the best of ``--repeats`` runs, in one
process. With ``--workers 1,2`` it also times the run with the cells as Ray tasks on
that many CPUs (``crowdplan benchmark --workers``), checks that every row but the
seconds matches, and prints the wall time of each. The machine is shared: say what ran
beside when you quote a figure.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

from crowdplan.config import load_config  # noqa: E402
from crowdplan.distributed.benchmark import benchmark_cells  # noqa: E402
from crowdplan.evaluation.benchmark import EPISODES, SUITE, select_cells  # noqa: E402
from crowdplan.evaluation.shards import PolicySpec  # noqa: E402


def _timed(base, spec: PolicySpec, cells, episodes: int, batch: int, workers: int) -> tuple[float, dict]:
    """(wall seconds, result) of one run in this process (``workers`` 1) or as Ray tasks."""
    t0 = time.perf_counter()
    result = benchmark_cells(base, spec, cells, episodes, batch, workers)
    return time.perf_counter() - t0, result


def _rows(result: dict) -> str:
    """The cells' rows but their seconds, as text (so that a NaN equals a NaN)."""
    return json.dumps({c: {k: v for k, v in r.items() if k != "seconds"} for c, r in result["cells"].items()})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="dvl")
    parser.add_argument("--episodes", type=int, default=EPISODES, help=f"test cases per cell (default {EPISODES})")
    parser.add_argument(
        "--batch", type=int, default=10, help="episodes stepped at once (crowdplan benchmark's default)"
    )
    parser.add_argument("--cells", help="comma-separated subset (default: every cell)")
    parser.add_argument("--model", help="run folder, checkpoint or shipped weights (default: the shipped ones)")
    parser.add_argument("--shield", action="store_true", help="behind the safety shield")
    parser.add_argument("--workers", default="1", help="comma-separated worker counts to time, e.g. 1,2")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    base = load_config()
    spec = PolicySpec(args.policy, args.model, nearest=True, shield=args.shield)  # as crowdplan benchmark
    cells = select_cells(args.cells)
    counts = sorted({int(w) for w in args.workers.split(",")} | {1})
    timed = {w: [_timed(base, spec, cells, args.episodes, args.batch, w) for _ in range(args.repeats)] for w in counts}
    best = min((r for _, r in timed[1]), key=lambda r: r["seconds"])
    print(f"{args.policy} on {SUITE}: {len(cells)} cells x {args.episodes} test cases, batch {args.batch}")
    print("| cell | seconds |")
    print("|---|---|")
    for cell, row in best["cells"].items():
        print(f"| {cell} | {row['seconds']:.1f} |")
    print(f"| total (best of {args.repeats}) | {best['seconds']:.1f} |")
    print(f"mean success {best['mean_success']:.3f}")
    if len(counts) > 1:
        print()
        print("| workers | wall s (best) | cells' seconds summed | rows as one process |")
        print("|---|---|---|---|")
        for w in counts:
            wall, result = min(timed[w], key=lambda t: t[0])
            same = "yes" if _rows(result) == _rows(best) else "NO"
            print(f"| {w} | {wall:.1f} | {result['seconds']:.1f} | {same} |")


if __name__ == "__main__":
    main()
