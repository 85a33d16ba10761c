"""``crowdplan benchmark``: one policy on the fixed cells of :mod:`crowdplan.evaluation.benchmark`, or the leaderboard.

``--table DIR`` evaluates nothing: it writes the leaderboard Markdown of the results in DIR
(:mod:`crowdplan.evaluation.leaderboard`) to ``--md`` or standard output.
"""

from __future__ import annotations

import argparse
import re
import time

from crowdplan.cli.common import int_in, policy_help, positive_int
from crowdplan.config import load_config
from crowdplan.errors import CrowdplanError
from crowdplan.evaluation.benchmark import EPISODES


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "benchmark", help="evaluate a policy on the fixed cells of the benchmark suite, or write its leaderboard"
    )
    p.add_argument("--policy", default="orca", help=policy_help())
    p.add_argument("--model", help="run folder, checkpoint or name of shipped weights (default: the shipped weights)")
    p.add_argument(
        "--shield",
        action="store_true",
        help="veto actions that collide within the next second (A2CMP, DVL and SARL models)",
    )
    p.add_argument("--cells", help="comma-separated cells to run (default: all; an unknown name lists them)")
    p.add_argument("--episodes", type=positive_int, default=EPISODES, help=f"test cases per cell (default {EPISODES})")
    p.add_argument("--batch", type=int_in(1, 4096), default=10, help="episodes stepped at once (default 10)")
    p.add_argument(
        "--workers",
        type=int_in(1, 1024),
        default=1,
        help="run this many cells at once as Ray tasks, one CPU each (default 1: in this process); same rows",
    )
    p.add_argument("--out", help="folder for <label>.json and <label>.md (default: print the table only)")
    p.add_argument("--label", help="name of the policy in the results and their file names (default: --policy)")
    p.add_argument("--table", metavar="DIR", help="write the leaderboard of the results in DIR; evaluate nothing")
    p.add_argument("--md", metavar="FILE", help="with --table: the Markdown file to write (default: print it)")
    p.add_argument("--readme", metavar="FILE", help="with --table: also refresh FILE's <!-- benchmark:means --> block")
    p.add_argument("--check", action="store_true", help="with --table --md: write nothing; fail if a file is stale")
    p.add_argument("--config", help="TOML file of settings the cells start from (defaults: the paper's)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override one setting under every cell (repeatable)",
    )
    p.set_defaults(func=run)


def _command(args: argparse.Namespace) -> str:
    """The command line that reproduces a result (its options that change the numbers)."""
    parts = ["crowdplan benchmark --policy", args.policy, "--episodes", str(args.episodes)]
    for flag, value in (("--model", args.model), ("--cells", args.cells), ("--config", args.config)):
        if value:
            parts += [flag, value]
    for item in args.overrides:
        parts += ["--set", item]
    if args.shield:
        parts.append("--shield")
    return " ".join(parts)


def table(args: argparse.Namespace) -> int:
    """``--table``: the leaderboard of a folder of results."""
    from pathlib import Path

    from crowdplan.evaluation.leaderboard import fill_readme, leaderboard_markdown, load_results

    results = load_results(args.table)
    source = args.table.rstrip("/")
    text = leaderboard_markdown(results, source, args.md) if args.md else leaderboard_markdown(results, source)
    if not args.md:
        if args.check or args.readme:
            raise CrowdplanError("--check and --readme need --md FILE, the leaderboard file to write")
        print(text, end="")
        return 0
    targets = {Path(args.md): text}
    if args.readme:
        readme = Path(args.readme)
        if not readme.is_file():
            raise CrowdplanError(f"--readme {str(readme)!r} does not exist; name the README to refresh")
        targets[readme] = fill_readme(readme.read_text(), results)
    stale = [p for p, t in targets.items() if not p.is_file() or p.read_text() != t]
    if args.check:
        if stale:
            names = ", ".join(str(p) for p in stale)
            raise CrowdplanError(f"{names} out of date with {args.table!r}; run `crowdplan benchmark --table ...`")
        return 0
    for path in stale:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(targets[path])
        print(f"wrote {path}")
    return 0


def run(args: argparse.Namespace) -> int:
    from crowdplan.distributed.benchmark import benchmark_cells  # Ray itself only for --workers > 1
    from crowdplan.evaluation.benchmark import select_cells, to_markdown, write_results
    from crowdplan.evaluation.shards import PolicySpec
    from crowdplan.paths import check_output_dir

    if args.table:
        return table(args)
    if args.md or args.check:
        raise CrowdplanError("--md and --check go with --table DIR")
    label = args.label or re.sub(r"[^A-Za-z0-9_.-]+", "_", args.policy)
    cells = select_cells(args.cells)
    if args.out:  # before any work
        check_output_dir(args.out, "--out folder")
    base = load_config(args.config, args.overrides)
    spec = PolicySpec(args.policy, args.model, nearest=True, shield=args.shield)  # fixed inputs read the nearest
    t0 = time.perf_counter()
    result = benchmark_cells(base, spec, cells, args.episodes, args.batch, args.workers)
    result["wall_seconds"], result["workers"] = time.perf_counter() - t0, args.workers
    result["model"] = args.model
    result["command"] = _command(args)
    if args.out:
        write_results(label, result, args.out)
    print(to_markdown(label, result))
    return 0
