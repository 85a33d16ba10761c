"""``crowdplan evaluate``: a policy on indexed test cases, printed as Table 3."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from crowdplan.cli.common import add_config_args, config_from_args, int_in, policy_help, positive_int


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evaluate", help="evaluate a policy on the test protocol (Table 3)")
    p.add_argument(
        "--policy",
        default="orca",
        help=policy_help(),
    )
    p.add_argument("--model", help="run folder, checkpoint or name of shipped weights (default: the shipped weights)")
    p.add_argument("--episodes", type=positive_int, help="number of test cases (default 500)")
    p.add_argument("--phase", choices=("test", "val"), help="case set (default test)")
    p.add_argument("--sample", action="store_true", help="sample actions from the policy instead of greedy (A2CMP)")
    p.add_argument(
        "--nearest-n", action="store_true", help="fixed-input DVL/A2CMP models read the nearest humans of larger crowds"
    )
    p.add_argument(
        "--shield",
        action="store_true",
        help="veto actions that collide within the next second (A2CMP, DVL, SARL; crowdplan.policies.shield)",
    )
    p.add_argument(
        "--batch", type=int_in(1, 4096), default=1, help="episodes stepped at once (1 gives true per-step latency)"
    )
    p.add_argument("--start", type=int_in(0), default=0, help="first test case (cases START..START+EPISODES-1)")
    p.add_argument(
        "--workers",
        type=int_in(1, 1024),
        default=1,
        help="split the cases into this many shards on Ray workers (crowdplan[ray])",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--csv", help="write one row per episode to this CSV file")
    p.add_argument("--records", help="save the episode records (.npz) for figures and animations")
    add_config_args(p)
    p.set_defaults(func=run)


def check_outputs(args: argparse.Namespace) -> None:
    """Check every file this command will write before the evaluation starts."""
    from crowdplan.paths import check_output_file

    if args.csv:
        check_output_file(args.csv, "--csv file")
    if args.records:
        check_output_file(args.records, "--records file")


def run(args: argparse.Namespace) -> int:
    from crowdplan.distributed.evaluate import evaluate_cases
    from crowdplan.evaluation.runner import strict_json, write_episode_csv
    from crowdplan.evaluation.shards import PolicySpec
    from crowdplan.evaluation.table import table3

    check_outputs(args)
    cfg = config_from_args(args)
    spec = PolicySpec(args.policy, args.model, "sample" if args.sample else "greedy", args.nearest_n, args.shield)
    result = evaluate_cases(
        cfg,
        spec,
        args.episodes,
        args.phase,
        args.start,
        args.workers,
        args.batch,
        not args.json,
        keep_records=bool(args.csv or args.records),
    )
    # The summary is printed before any file is written: should a disk fill meanwhile, the results are still shown.
    if args.json:
        print(json.dumps(strict_json({"policy": args.policy, **result.summary}), indent=2, allow_nan=False))
    else:
        s = result.summary
        print(table3({args.policy: s}))
        print(
            f"discomfort frequency {s['discomfort_frequency']:.3f}  "
            f"mean min separation {s['mean_min_separation_m']:.3f} m  mean return {s['mean_return']:.3f}  "
            f"path length {s['path_length_m']:.2f} m  ({s['episodes']} {s['phase']} cases)"
        )
    if args.csv:
        write_episode_csv(result, cfg, args.csv)
    if args.records:
        from crowdplan.records import save_records

        save_records(result.records, Path(args.records), cfg)
    return 0
