"""``crowdplan aggregate FOLDER...``: results tables over seeds from run folders (mean ± std, bootstrap CI)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("aggregate", help="results tables over seeds from sweep or reproduce folders")
    p.add_argument(
        "folders", nargs="+", help="folders holding runs with eval/summary.json (a sweep, reproduce --seeds)"
    )
    p.add_argument("--out", help="folder for results.json and results.md (default: the first folder)")
    p.add_argument(
        "--summaries",
        metavar="DIR",
        help="also write one summary file per policy and seed, <policy>-s<seed>.json, for crowdplan results",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from crowdplan.evaluation.aggregate import write_results, write_table_summaries

    _, md = write_results(args.folders, Path(args.out or args.folders[0]))
    print(md.read_text())
    if args.summaries:
        command = f"crowdplan aggregate {' '.join(args.folders)} --summaries {args.summaries}"
        files = write_table_summaries(args.folders, args.summaries, command)
        print(f"wrote {len(files)} summary files to {args.summaries}")
    return 0
