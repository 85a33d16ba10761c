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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from crowdplan.evaluation.aggregate import write_results

    _, md = write_results(args.folders, Path(args.out or args.folders[0]))
    print(md.read_text())
    return 0
