"""How obstacle edges are shown to a learned policy: a point of no size, or a disc of a human's size.

Usage::

    python benchmarks/map_aware_edges.py                     # shipped A2CMP-attention, obstacle cells, 30 cases
    python benchmarks/map_aware_edges.py --episodes 100 --policy sarl

The shipped models were trained among humans of one radius; shown an edge point as an
entity of radius 0, they read it as a human of that radius. This runs the policy through
:class:`crowdplan.policies.map_aware.MapAware` in the suite's obstacle cells with each
edge representation, untrained for walls, and prints success / collision / timeout.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402

from crowdplan.config import load_config  # noqa: E402
from crowdplan.evaluation.benchmark import CELLS, cell_config  # noqa: E402
from crowdplan.evaluation.runner import evaluate  # noqa: E402
from crowdplan.policies.map_aware import EDGE_RADIUS_M, MapAware  # noqa: E402
from crowdplan.policies.registry import make_policy  # noqa: E402

OBSTACLE_CELLS = [c for c in CELLS if any("world.scene=" in o for o in CELLS[c])]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="a2cmp_attention", help="a crowd-size-free model: a2cmp_attention, sarl")
    parser.add_argument("--episodes", type=int, default=30, help="test cases per cell (default 30)")
    parser.add_argument("--cells", default=",".join(OBSTACLE_CELLS), help="comma-separated suite cells")
    args = parser.parse_args()
    radii = (0.0, EDGE_RADIUS_M)
    print(f"{args.policy} through MapAware, {args.episodes} test cases per cell; success / collision / timeout")
    print("| cell | " + " | ".join(f"edge radius {r} m" for r in radii) + " |")
    print("|---|" + "---|" * len(radii))
    for cell in args.cells.split(","):
        cfg = cell_config(load_config(), cell)
        row = []
        for radius in radii:
            policy = MapAware(make_policy(args.policy, cfg), edge_radius_m=radius)
            s = evaluate(cfg, policy, args.episodes, "test", batch_size=10).summary
            row.append(f"{s['success_rate']:.2f} / {s['collision_rate']:.2f} / {s['timeout_rate']:.2f}")
        print(f"| {cell} | " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()
