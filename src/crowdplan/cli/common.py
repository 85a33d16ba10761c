"""Arguments and helpers shared by the subcommands."""

from __future__ import annotations

import argparse

from crowdplan.config import Config, load_config


def add_config_args(p: argparse.ArgumentParser) -> None:
    """``--config FILE``, ``--set section.key=value`` and the common scenario shortcuts."""
    p.add_argument("--config", help="TOML file of settings (defaults: the paper's)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override one setting, e.g. --set sim.n_humans=10 (repeatable)",
    )
    p.add_argument("--humans", type=int, help="number of humans (sim.n_humans)")
    p.add_argument("--scenario", choices=("circle_crossing", "square_crossing"), help="sim.scenario")
    p.add_argument(
        "--unicycle",
        action="store_true",
        help="unicycle robot: moves along its heading and turns at most sim.max_turn_rad a step",
    )
    vis = p.add_mutually_exclusive_group()
    vis.add_argument(
        "--visible", dest="visible", action="store_true", default=None, help="robot visible to humans (default)"
    )
    vis.add_argument(
        "--invisible", dest="visible", action="store_false", help="humans ignore the robot (CrowdNav's setting)"
    )


def config_from_args(args: argparse.Namespace, base_overrides: list[str] | None = None) -> Config:
    overrides = list(base_overrides or []) + list(args.overrides)
    if getattr(args, "humans", None) is not None:
        overrides.append(f"sim.n_humans={args.humans}")
    if getattr(args, "scenario", None):
        overrides.append(f"sim.scenario={args.scenario}")
    if getattr(args, "unicycle", False):
        overrides.append("sim.kinematics=unicycle")
    if getattr(args, "visible", None) is not None:
        overrides.append(f"sim.robot_visible={'true' if args.visible else 'false'}")
    return load_config(args.config, overrides)
