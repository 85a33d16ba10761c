"""``crowdplan train dvl|a2cmp``: one training run into a run folder, resumable."""

from __future__ import annotations

import argparse
from pathlib import Path

from crowdplan.cli.common import (
    add_config_args,
    config_from_args,
    non_negative_int,
    positive_int,
    refuse_settings_on_resume,
)
from crowdplan.errors import CrowdplanError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="train DVL or A2CMP (run folder with config, metrics and checkpoints)")
    p.add_argument("algo", choices=("dvl", "a2cmp"), help="algorithm")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--out", help="new run folder (default runs/<algo>-seed<seed>)")
    where.add_argument("--resume", metavar="RUN_DIR", help="continue a killed run from its last checkpoint")
    p.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    p.add_argument(
        "--rl-episodes",
        type=positive_int,
        metavar="N",
        help="with --resume: train on to N RL episodes in all, more than the run was set to (recorded in its "
        "config.toml); the run a schedule of N makes from the start",
    )
    p.add_argument("--seed", type=non_negative_int, help="training seed (config key seed)")
    p.add_argument(
        "--teacher", help="A2CMP: DVL run folder or checkpoint giving the demonstrations (default: shipped DVL)"
    )
    p.add_argument("--no-il", action="store_true", help="A2CMP without imitation learning (the paper's ablation)")
    p.add_argument(
        "--init",
        metavar="RUN",
        help="A2CMP: start RL from this A2CMP run's weights instead of imitation (a2cmp.init_from)",
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        default=1,
        help="processes that collect the demonstrations and, for DVL, step one ensemble member beside the "
        "others; the run is the same for any number",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_config_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from crowdplan.config.legacy import load_stored_config
    from crowdplan.training.runs import RunDirError
    from crowdplan.training.train import train

    if args.workers > 1 and args.algo == "a2cmp" and (args.no_il or args.init):
        raise CrowdplanError(
            "--workers spreads A2CMP's demonstrations over processes, and this run collects none; drop --workers"
        )
    if args.resume:
        run_dir = Path(args.resume)
        refuse_settings_on_resume(args, str(run_dir), ("seed", "no_il", "init"))
        if not (run_dir / "config.toml").is_file():
            raise RunDirError(f"cannot resume {str(run_dir)!r}: it holds no config.toml")
        cfg = load_stored_config(run_dir / "config.toml")
        if args.rl_episodes is not None:
            from crowdplan.training.longer import with_rl_episodes

            cfg = with_rl_episodes(cfg, args.algo, args.rl_episodes)
    else:
        if args.rl_episodes is not None:
            raise CrowdplanError(
                f"--rl-episodes lengthens a resumed run; for a new one pass --set {args.algo}.rl_episodes="
                f"{args.rl_episodes}"
            )
        extra = [f"seed={args.seed}"] if args.seed is not None else []
        if args.no_il:
            extra.append("a2cmp.imitation=false")
        if args.init:
            extra.append(f"a2cmp.init_from={args.init}")
        cfg = config_from_args(args, extra)
        run_dir = Path(args.out or f"runs/{args.algo}{'-noil' if args.no_il else ''}-seed{cfg.seed}")
    best = train(
        args.algo,
        cfg,
        run_dir,
        resume=bool(args.resume),
        overwrite=args.overwrite,
        teacher=args.teacher,
        progress=not args.quiet,
        workers=args.workers,
    )
    print(f"best checkpoint: {best}")
    return 0
