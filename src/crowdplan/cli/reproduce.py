"""``crowdplan reproduce``: the whole paper pipeline into one folder, resumable."""

from __future__ import annotations

import argparse
import json
import tomllib
from importlib import resources

from crowdplan.cli.common import (
    add_config_args,
    config_from_args,
    config_overrides,
    int_in,
    non_negative_int,
    positive_int,
    refuse_settings_on_resume,
)


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="ORCA demos -> DVL -> A2CMP (+ without IL) -> Table 3, Figure 4, report")
    p.add_argument("--out", default="runs/reproduce", help="output folder (default runs/reproduce)")
    p.add_argument("--resume", action="store_true", help="continue a stopped run in --out with its own settings")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out (only a crowdplan folder)")
    p.add_argument("--seed", type=non_negative_int, help="training seed (default 0)")
    p.add_argument(
        "--seeds",
        type=seed_list,
        help="comma-separated seeds: one full run per seed in OUT/seed<k>, as sweep tasks on Ray, then mean and spread",
    )
    p.add_argument(
        "--episodes", type=positive_int, help="test cases per policy (default eval.episodes: 500; --quick: 10)"
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="tiny budgets (configs/quick.toml, on top of --config) that only check the pipeline runs",
    )
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument(
        "--serial",
        action="store_true",
        help="train the ablation after DVL instead of beside it on a second core; with --seeds: every task "
        "one after another in this process, without Ray",
    )
    p.add_argument("--address", help="with --seeds: the Ray cluster to run on (default: start one here)")
    p.add_argument("--cpus", type=int_in(1, 4096), help="with --seeds: CPUs of the local Ray instance (default all)")
    add_config_args(p)
    p.set_defaults(func=run)


def seed_list(text: str) -> list[int]:
    """An argparse type: distinct non-negative seeds, comma-separated."""
    seeds = [non_negative_int(x) for x in text.split(",") if x.strip()]
    if not seeds or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"expected distinct comma-separated seeds, got {text[:40]!r}")
    return seeds


def quick_overrides() -> list[str]:
    """configs/quick.toml as ``section.key=value`` overrides, so that it applies on top of any --config."""
    data = tomllib.loads((resources.files("crowdplan") / "configs" / "quick.toml").read_text())
    out: list[str] = []
    for key, value in data.items():
        if isinstance(value, dict):
            out.extend(f"{key}.{k}={json.dumps(v)}" for k, v in value.items())
        else:
            out.append(f"{key}={json.dumps(value)}")
    return out


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from crowdplan.errors import CrowdplanError
    from crowdplan.pipeline import Pipeline

    if args.resume:
        refuse_settings_on_resume(args, args.out, ("seed", "episodes", "quick"))
    out = Path(args.out)
    if args.seeds or (args.resume and (out / "sweep.json").is_file()):
        return _run_seeds(args, out)
    if args.address or args.cpus:
        raise CrowdplanError("--address and --cpus spread the seeds of --seeds over Ray; drop them for one seed")
    seed = args.seed or 0
    cfg = config_from_args(args, [*(quick_overrides() if args.quick else []), f"seed={seed}"])
    episodes = args.episodes if args.episodes is not None else cfg.eval.episodes
    pipe = Pipeline(
        cfg,
        out,
        resume=args.resume,
        overwrite=args.overwrite and not args.resume,
        episodes=episodes,
        progress=not args.quiet,
        parallel=not args.serial,
        **({"report_animations": 1, "report_frames": 30} if args.quick else {}),
    )
    print(f"report: {pipe.run()}")
    return 0


def _run_seeds(args: argparse.Namespace, out) -> int:
    """Several seeds as one sweep (crowdplan.distributed.reproduce), on Ray unless --serial."""
    from crowdplan.distributed.reproduce import plan, run_seeds, sweep_text
    from crowdplan.distributed.sweep import SweepError
    from crowdplan.paths import check_output_dir

    if args.serial and (args.address or args.cpus):
        raise SweepError("--serial runs the seeds in this process; drop --address and --cpus, or drop --serial")
    if args.address and args.cpus:
        raise SweepError("--cpus sizes a local Ray instance; a cluster at --address brings its own CPUs")
    if not args.serial:
        from crowdplan.distributed.ray_env import check_reachable, import_ray

        import_ray()  # before any folder is made: a missing extra is a one-line error naming it
        if args.address:
            check_reachable(args.address)
    check_output_dir(out, "--out folder")
    text = None
    if not args.resume:
        base = quick_overrides() if args.quick else []
        cfg = config_from_args(args, base)  # checks the settings before anything runs
        episodes = args.episodes if args.episodes is not None else cfg.eval.episodes
        report = (1, 30) if args.quick else (2, 80)
        text = sweep_text(args.config, config_overrides(args, base), args.seeds, episodes, report)
    spec, resume = plan(out, text, args.seeds, args.resume, args.overwrite)
    say = None if args.quiet else (lambda msg: print(f"[reproduce] {msg}", flush=True))
    table = run_seeds(spec, out, resume, args.overwrite, args.serial, args.address, args.cpus, say)
    for seed in spec.seeds:
        print(f"report: {out / f'seed{seed}' / 'report.html'}")
    print(table)
    return 0
