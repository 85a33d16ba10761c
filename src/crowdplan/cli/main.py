"""Entry point of the ``crowdplan`` console script."""

from __future__ import annotations

import argparse
import importlib
import sys

# Subcommand modules under crowdplan.cli; each has add_parser(sub) that sets ``func``.
COMMANDS = ("evaluate", "train", "reproduce", "demo", "render", "plot", "report", "ship")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="crowdplan", description="Robot motion planning in dense, dynamic crowds.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"crowdplan.cli.{name}").add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from crowdplan.errors import CrowdplanError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CrowdplanError as err:
        print(f"crowdplan: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("crowdplan: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
