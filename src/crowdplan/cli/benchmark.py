"""``crowdplan benchmark``: one policy on the fixed matrix of cells of :mod:`crowdplan.evaluation.benchmark`."""

from __future__ import annotations

import argparse

from crowdplan.cli.common import int_in, positive_int
from crowdplan.config import load_config


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("benchmark", help="evaluate a policy on the fixed cells of the benchmark suite (skeleton)")
    p.add_argument("--policy", default="orca", help="orca, dvl, sarl, a2cmp, a2cmp_attention or straight")
    p.add_argument("--model", help="run folder, checkpoint or name of shipped weights (default: the shipped weights)")
    p.add_argument("--cells", help="comma-separated cells to run (default: all; an unknown name lists them)")
    p.add_argument("--episodes", type=positive_int, default=100, help="test cases per cell (default 100)")
    p.add_argument("--batch", type=int_in(1, 4096), default=10, help="episodes stepped at once (default 10)")
    p.add_argument("--out", help="folder for <policy>.json and <policy>.md (default: print the table only)")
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


def run(args: argparse.Namespace) -> int:
    from crowdplan.evaluation.benchmark import run_benchmark, select_cells, to_markdown, write_results
    from crowdplan.paths import check_output_dir
    from crowdplan.policies.registry import make_policy

    cells = select_cells(args.cells)
    if args.out:  # before any work
        check_output_dir(args.out, "--out folder")
    base = load_config(args.config, args.overrides)

    def policy_for(cfg):
        policy = make_policy(args.policy, cfg, args.model)
        if hasattr(policy, "crowd"):  # fixed-input models read the nearest humans of larger crowds
            policy.crowd = "nearest"
        return policy

    result = run_benchmark(base, policy_for, cells, args.episodes, args.batch)
    if args.out:
        write_results(args.policy, result, args.out)
    print(to_markdown(args.policy, result))
    return 0
