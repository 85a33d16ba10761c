"""Why the doorway among social-force humans is hard: how often its humans jam, with and without a robot.

Usage::

    python benchmarks/doorway_jams.py                  # 100 validation cases of corridor-sf-5
    python benchmarks/doorway_jams.py --episodes 20 --cell corridor-orca-5

A *jam* is an episode of at least 15 s in which some human, more than 1 m from its goal,
averages under 0.05 m/s over the episode's last 10 s: it has stopped short of where it
is going and stays stopped. Rows: the ORCA robot with the robot invisible (the humans
meet only each other), the ORCA robot visible, and the shipped ``a2cmp_robust`` behind
the shield. Validation cases only. Prints one Markdown row per robot: its outcome
rates and the jammed episodes out of those long enough to count.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402

import numpy as np  # noqa: E402

from crowdplan.config import load_config  # noqa: E402
from crowdplan.errors import CrowdplanError  # noqa: E402
from crowdplan.evaluation.benchmark import cell_config, select_cells  # noqa: E402
from crowdplan.evaluation.runner import evaluate  # noqa: E402
from crowdplan.policies.registry import make_policy  # noqa: E402

WINDOW_S = 10.0  # a jammed human stays stopped this long, at the end of the episode
STOPPED_MPS = 0.05
FAR_M = 1.0
ROBOTS = {  # label: (policy, shield, extra overrides)
    "ORCA robot, invisible to the humans": ("orca", False, ("sim.robot_visible=false",)),
    "ORCA robot, visible": ("orca", False, ()),
    "a2cmp_robust + shield, visible": ("a2cmp_robust", True, ()),
}


def jammed(rec, window_steps: int) -> bool | None:
    """Whether some human stopped short of its goal for the last ``window_steps`` steps (None: too short)."""
    if rec.humans.shape[0] < 1.5 * window_steps:
        return None
    last = rec.humans[-window_steps:]
    speed = np.hypot(last[..., 2], last[..., 3]).mean(axis=0)
    far = np.linalg.norm(rec.humans[-1, :, :2] - rec.human_goals, axis=1) > FAR_M
    return bool(np.any((speed < STOPPED_MPS) & far))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cell", default="corridor-sf-5", help="suite cell (default corridor-sf-5)")
    ap.add_argument("--episodes", type=int, default=100, help="validation cases (default 100)")
    args = ap.parse_args(argv)
    try:
        cells = select_cells(args.cell)
        if len(cells) != 1:
            raise CrowdplanError(f"--cell takes one suite cell, got {len(cells)}: {', '.join(cells)}")
        cell = cells[0]
        print(f"| robot in {cell} | success | collision | timeout | jammed episodes |")
        print("|---|---|---|---|---|")
        for label, (name, shield, extra) in ROBOTS.items():
            cfg = cell_config(load_config(None, []), cell, extra)
            policy = make_policy(name, cfg, None, crowd="nearest", shield=shield)
            result = evaluate(cfg, policy, args.episodes, "val", batch_size=10)
            flags = [jammed(r, round(WINDOW_S / cfg.sim.time_step_s)) for r in result.records]
            long = [f for f in flags if f is not None]
            s = result.summary
            rates = f"{s['success_rate']:.2f} | {s['collision_rate']:.2f} | {s['timeout_rate']:.2f}"
            print(f"| {label} | {rates} | {sum(long)} of {len(long)} |", flush=True)
    except CrowdplanError as err:
        print(f"doorway_jams: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
