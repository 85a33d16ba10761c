"""How far ahead the safety shield should look: success of a shielded model for several horizons.

Usage::

    python benchmarks/shield_horizon.py                        # the shipped a2cmp_robust, horizons 1,2,3,4,6,8
    python benchmarks/shield_horizon.py --horizons 1,4 --model RUN --suite-cases 20 --crowd-cases 20

Validation cases only (never the test cases the tables report): ``--suite-cases`` in each of the
benchmark suite's 18 cells, and ``--crowd-cases`` in each of three crowds that ignore the robot
(10, 20 and 30 constant-velocity walkers at 0.5-2.0 m/s crossing a square, radii 0.3-0.5 m), the
kind of crowd that recorded pedestrians are. Prints one Markdown row per horizon: each group's mean
success and the crowds' cells.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402

from crowdplan.config import load_config  # noqa: E402
from crowdplan.errors import CrowdplanError  # noqa: E402
from crowdplan.evaluation.benchmark import CELLS, cell_config  # noqa: E402
from crowdplan.evaluation.runner import evaluate  # noqa: E402
from crowdplan.policies.registry import make_policy  # noqa: E402
from crowdplan.policies.shield import Shielded  # noqa: E402

_CV = ('world.human_models=["constant_velocity"]', "world.model_shares=[1]", "world.human_v_pref_range=[0.5,2.0]")
CROWDS = {
    f"square-cv-{n}": (f"sim.n_humans={n}", "sim.scenario=square_crossing", f"sim.square_width_m={w}", *_CV)
    for n, w in ((10, 10), (20, 12), (30, 14))
}


def _horizons(text: str) -> list[int]:
    try:
        values = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        values = []
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"expected positive whole numbers of steps like 1,2,4, got {text!r}")
    return values


def success(cfg, model: str | None, horizon: int, cases: int) -> float:
    policy = Shielded(make_policy("a2cmp_robust", cfg, model=model, crowd="nearest"), horizon)
    return evaluate(cfg, policy, cases, "val", batch_size=10).summary["success_rate"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizons", type=_horizons, default=[1, 2, 3, 4, 6, 8], help="steps (default 1,2,3,4,6,8)")
    ap.add_argument("--model", help="a2cmp_robust run folder or checkpoint (default: the shipped weights)")
    ap.add_argument("--suite-cases", type=int, default=50, help="validation cases per suite cell (default 50)")
    ap.add_argument("--crowd-cases", type=int, default=100, help="validation cases per crowd (default 100)")
    args = ap.parse_args(argv)
    base = load_config(None, [])
    crowds = {name: load_config(None, [*over, "world.human_radius_range=[0.3,0.5]"]) for name, over in CROWDS.items()}
    print("| horizon (steps) | suite mean | crowds mean | " + " | ".join(CROWDS) + " |")
    print("|---" * (3 + len(CROWDS)) + "|")
    try:
        for h in args.horizons:
            suite = [success(cell_config(base, c), args.model, h, args.suite_cases) for c in CELLS]
            crowd = [success(cfg, args.model, h, args.crowd_cases) for cfg in crowds.values()]
            cells = " | ".join(f"{v:.2f}" for v in crowd)
            print(f"| {h} | {sum(suite) / len(suite):.3f} | {sum(crowd) / len(crowd):.3f} | {cells} |", flush=True)
    except CrowdplanError as err:
        print(f"shield_horizon: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
