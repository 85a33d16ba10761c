"""``crowdplan report``: one self-contained HTML page (and a Markdown twin) of a training or reproduce run."""

from __future__ import annotations

import argparse
from pathlib import Path

from crowdplan.cli.common import dpi_int, int_in, non_negative_int, positive_int


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="self-contained HTML + Markdown report: config, Table 3, curves, trajectories")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a reproduce folder or a training-run folder")
    p.add_argument("--out", help="HTML file to write (default RUN_DIR/report.html); report.md goes beside it")
    p.add_argument(
        "--cases", type=non_negative_int, default=4, help="trajectories per policy (default 4, as in Fig. 5)"
    )
    p.add_argument(
        "--animations", type=non_negative_int, default=2, help="GIFs per policy (default 2: first case, first failure)"
    )
    p.add_argument("--window", type=positive_int, default=100, help="moving-average window of the training curves")
    p.add_argument(
        "--dpi", type=dpi_int, default=90, help="figure resolution; animations use 80%% of it (sets the file size)"
    )
    p.add_argument("--max-frames", type=int_in(2), default=80, help="frames per animation at most")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from crowdplan.visualization.report import write_report

    out = Path(args.out) if args.out else Path(args.run_dir) / "report.html"
    html_path, md_path = write_report(
        args.run_dir,
        out,
        cases=args.cases,
        animations=args.animations,
        window=args.window,
        dpi=args.dpi,
        max_frames=args.max_frames,
    )
    print(f"wrote {html_path} ({html_path.stat().st_size / 1e6:.1f} MB, self-contained) and {md_path}")
    return 0
