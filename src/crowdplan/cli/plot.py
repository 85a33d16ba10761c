"""``crowdplan plot``: training curves (paper Figure 4) of one or more run folders, overlaid."""

from __future__ import annotations

import argparse

from crowdplan.cli.common import dpi_int, fraction, positive_int


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="training curves (paper Fig. 4) from run folders' metrics.jsonl")
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="training-run folders (or a reproduce folder)")
    p.add_argument("--out", default="curves.png", help="figure to write (default curves.png)")
    p.add_argument("--window", type=positive_int, default=100, help="moving-average window in episodes (default 100)")
    p.add_argument(
        "--tolerance",
        type=fraction,
        default=0.1,
        help="convergence band as a fraction of the smoothed reward's range (default 0.1)",
    )
    p.add_argument("--labels", help="comma-separated legend labels, one per run (default: run.json's algo)")
    p.add_argument("--dpi", type=dpi_int, default=100, help="resolution")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from crowdplan.errors import CrowdplanError
    from crowdplan.paths import FIGURE_SUFFIXES, check_output_file
    from crowdplan.visualization.curves import find_runs, plot_training_curves

    check_output_file(args.out, "--out figure", FIGURE_SUFFIXES)

    labels = [s.strip() for s in args.labels.split(",")] if args.labels else None
    if labels is not None and len(labels) != len(find_runs(args.run_dirs)):
        raise CrowdplanError(f"--labels gives {len(labels)} labels for {len(find_runs(args.run_dirs))} runs")
    summaries = plot_training_curves(
        args.run_dirs, args.out, window=args.window, tolerance=args.tolerance, labels=labels, dpi=args.dpi
    )
    for s in summaries:
        conv = s.convergence_episode if s.convergence_episode is not None else "not yet"
        print(
            f"{s.label}: {s.episodes} episodes, final reward MA {s.final_reward_ma:.3f}, success "
            f"{s.final_success_rate:.2f}, collision {s.final_collision_rate:.2f}, converged at episode {conv}, "
            f"reaches the shared level {s.level:.3f} at episode {s.level_episode or 'never'}"
        )
    print(f"wrote {args.out}")
    return 0
