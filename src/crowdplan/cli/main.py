"""Entry point of the ``crowdplan`` console script."""

from __future__ import annotations

import os

# crowdplan's networks and matrices are tiny: BLAS and OpenMP threads only add overhead and
# contention (a DVL decision took 1.9 ms with two OpenBLAS threads, 0.3 ms with one). Set before
# numpy or torch is imported; an explicit setting in the environment wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import sys  # noqa: E402

# Subcommand modules under crowdplan.cli; each has add_parser(sub) that sets ``func``.
COMMANDS = (
    "evaluate",
    "benchmark",
    "train",
    "reproduce",
    "demo",
    "render",
    "plot",
    "report",
    "ship",
    "sweep",
    "aggregate",
    "results",
)


def build_parser() -> argparse.ArgumentParser:
    from crowdplan.cli.common import Parser
    from crowdplan.provenance import crowdplan_version

    parser = Parser(prog="crowdplan", description="Robot motion planning in dense, dynamic crowds.")
    parser.add_argument("--version", action="version", version=f"crowdplan {crowdplan_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"crowdplan.cli.{name}").add_parser(sub)
    return parser


def _os_error_types() -> tuple[type[BaseException], ...]:
    """OS-level failures (disk full, permissions, a path that vanished), incl. safetensors' own write error."""
    try:
        from safetensors import SafetensorError
    except ImportError:  # pragma: no cover - safetensors is a dependency
        return (OSError,)
    return (OSError, SafetensorError)


def _one_line(err: BaseException) -> str:
    if isinstance(err, OSError) and err.strerror:
        where = f": {err.filename!r}" if err.filename else ""
        return f"{err.strerror}{where}"
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def main(argv: list[str] | None = None) -> int:
    from crowdplan.errors import CrowdplanError

    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CrowdplanError as err:
        print(f"crowdplan: error: {err}", file=sys.stderr)
        return 2
    except _os_error_types() as err:
        # Last line of defence: paths are checked before work starts (crowdplan/paths.py), but a disk can
        # still fill or a folder vanish mid-run. Programming errors (TypeError, ...) still raise.
        print(f"crowdplan: error: {type(err).__name__}: {_one_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("crowdplan: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
