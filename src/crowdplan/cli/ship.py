"""``crowdplan ship-weights``: put trained models into the package, with how they were made.

``crowdplan ship-weights REPRO_DIR`` ships a reproduce run's DVL and A2CMP;
``crowdplan ship-weights --run RUN_DIR --name NAME`` ships one training run's
best model (e.g. an attention A2CMP) after evaluating it on the test cases.
"""

from __future__ import annotations

import argparse

from crowdplan.cli.common import positive_int


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ship-weights", help="copy trained models into the package weights, with their provenance")
    p.add_argument("repro_dir", nargs="?", help="folder written by `crowdplan reproduce` (ships its dvl and a2cmp)")
    p.add_argument("--run", help="one training run folder to ship instead")
    p.add_argument("--name", help="with --run: the shipped model's name, e.g. a2cmp_attention")
    p.add_argument(
        "--episodes", type=positive_int, default=500, help="with --run: test cases for the provenance (default 500)"
    )
    p.add_argument("--dest", help="destination folder (default: the package's weights/)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from crowdplan.errors import CrowdplanError
    from crowdplan.training.shipping import WEIGHTS_DIR, ship, ship_run

    dest = args.dest or WEIGHTS_DIR
    if (args.repro_dir is None) == (args.run is None):
        raise CrowdplanError("pass either a reproduce folder or --run RUN_DIR --name NAME")
    if args.repro_dir is not None:
        paths = ship(args.repro_dir, dest)
    else:
        if not args.name:
            raise CrowdplanError("--run needs --name (the shipped model's name, e.g. a2cmp_attention)")
        from crowdplan.config.legacy import config_from_stored_toml
        from crowdplan.evaluation.runner import evaluate
        from crowdplan.policies.loading import load_policy

        policy = load_policy("a2cmp" if args.name.startswith("a2cmp") else "dvl", args.run)
        cfg = config_from_stored_toml(policy.checkpoint_meta["config_toml"])
        summary = evaluate(cfg, policy, args.episodes, "test", progress=False).summary
        paths = [ship_run(args.run, args.name, dest, test_summary=summary)]
    for path in paths:
        print(f"wrote {path}")
    return 0
