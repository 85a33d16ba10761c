"""Arguments and helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import math
import sys
import typing
from collections.abc import Callable

from crowdplan.config import Config, load_config

# Largest figure resolution: 1000 dpi already gives a 5000-pixel frame; more only exhausts memory.
MAX_DPI = 1000
MAX_COUNT = 10_000_000  # any count of cases, frames, labels or steps on the command line


def policy_help() -> str:
    """The --policy help of every command that takes one: the registry's names, then the plug-in forms."""
    from crowdplan.policies.registry import POLICY_NAMES

    return f"{', '.join(POLICY_NAMES)}, a plug-in module:factory or file.py:factory, or sb3:model.zip (docs/plugins.md)"


class Parser(argparse.ArgumentParser):
    """argparse with crowdplan's error format: one line, ``crowdplan: error: ...``, exit status 2."""

    def error(self, message: str) -> typing.NoReturn:
        where = self.prog.removeprefix("crowdplan").strip()
        hint = f"crowdplan {where} --help" if where else "crowdplan --help"
        print(f"crowdplan: error: {f'{where}: ' if where else ''}{message} (see {hint})", file=sys.stderr)
        sys.exit(2)


def int_in(lo: int, hi: int = MAX_COUNT, what: str | None = None) -> Callable[[str], int]:
    """An argparse type: an integer in ``[lo, hi]``, with a one-line message otherwise."""
    what = what or ("a positive integer" if lo == 1 else "a non-negative integer" if lo == 0 else "an integer")

    def parse(text: str) -> int:
        try:
            value = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text[:40]!r}") from None
        if value < lo:
            raise argparse.ArgumentTypeError(
                f"expected {what}, got {value}" if lo in (0, 1) else f"expected {what} of at least {lo}, got {value}"
            )
        if value > hi:
            raise argparse.ArgumentTypeError(f"expected {what} of at most {hi}, got {value}")
        return value

    parse.__name__ = what
    return parse


def positive_float(text: str) -> float:
    """An argparse type: a finite number above zero."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text[:40]!r}") from None
    if not (math.isfinite(value) and 0 < value <= MAX_COUNT):
        raise argparse.ArgumentTypeError(f"expected a positive finite number up to {MAX_COUNT}, got {text[:40]!r}")
    return value


def fraction(text: str) -> float:
    """An argparse type: a number in (0, 1]."""
    value = positive_float(text)
    if value > 1:
        raise argparse.ArgumentTypeError(f"expected a fraction in (0, 1], got {text[:40]!r}")
    return value


positive_int = int_in(1)
non_negative_int = int_in(0)
dpi_int = int_in(1, MAX_DPI, "a resolution in dots per inch")


def add_config_args(p: argparse.ArgumentParser) -> None:
    """``--config FILE``, ``--set section.key=value`` and the common scenario shortcuts."""
    p.add_argument("--config", help="TOML file of settings, or a preset: paper, table2, quick (default: crowdplan's)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override one setting, e.g. --set sim.n_humans=10 (repeatable)",
    )
    p.add_argument("--humans", type=non_negative_int, help="number of humans (sim.n_humans)")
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
    return load_config(args.config, config_overrides(args, base_overrides))


def config_overrides(args: argparse.Namespace, base_overrides: list[str] | None = None) -> list[str]:
    """``base_overrides``, then --set, then the scenario shortcuts, as ``section.key=value`` strings."""
    overrides = list(base_overrides or []) + list(args.overrides)
    if getattr(args, "humans", None) is not None:
        overrides.append(f"sim.n_humans={args.humans}")
    if getattr(args, "scenario", None):
        overrides.append(f"sim.scenario={args.scenario}")
    if getattr(args, "unicycle", False):
        overrides.append("sim.kinematics=unicycle")
    if getattr(args, "visible", None) is not None:
        overrides.append(f"sim.robot_visible={'true' if args.visible else 'false'}")
    return overrides


# Flags that choose a run's settings: a resumed run keeps its own (config.toml), so they are refused.
SETTING_FLAGS = {
    "config": "--config",
    "overrides": "--set",
    "humans": "--humans",
    "scenario": "--scenario",
    "unicycle": "--unicycle",
    "visible": "--visible/--invisible",
}


def refuse_settings_on_resume(args: argparse.Namespace, run_dir: str, extra: tuple[str, ...] = ()) -> None:
    """One-line error for settings flags given with --resume: the run's own settings are used."""
    names = {**SETTING_FLAGS, **{k: "--" + k.replace("_", "-") for k in extra}}
    given = [flag for key, flag in names.items() if _given(key, getattr(args, key, None))]
    if given:
        from crowdplan.training.runs import RunDirError

        raise RunDirError(
            f"--resume continues {run_dir!r} with its own settings ({run_dir}/config.toml); drop {', '.join(given)}"
        )


def _given(key: str, value) -> bool:
    if key == "visible":  # None unless --visible or --invisible
        return value is not None
    return value not in (None, False, [])
