"""``crowdplan ship-weights REPRO_DIR``: put a reproduce run's DVL and A2CMP into the package."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ship-weights", help="copy a reproduce run's best DVL and A2CMP into the package weights")
    p.add_argument("repro_dir", help="folder written by `crowdplan reproduce`")
    p.add_argument("--dest", help="destination folder (default: the package's weights/)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from crowdplan.training.shipping import WEIGHTS_DIR, ship

    for path in ship(args.repro_dir, args.dest or WEIGHTS_DIR):
        print(f"wrote {path}")
    return 0
