"""``crowdplan reproduce``: the whole paper pipeline into one folder, resumable."""

from __future__ import annotations

import argparse
from importlib import resources

from crowdplan.cli.common import add_config_args, config_from_args


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="ORCA demos -> DVL -> A2CMP (+ without IL) -> Table 3, Figure 4, report")
    p.add_argument("--out", default="runs/reproduce", help="output folder (default runs/reproduce)")
    p.add_argument("--resume", action="store_true", help="continue a stopped run in --out")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    p.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    p.add_argument("--seeds", help="comma-separated seeds: one full run per seed in OUT/seed<k>, then mean and spread")
    p.add_argument("--episodes", type=int, default=500, help="test cases per policy (default 500)")
    p.add_argument("--quick", action="store_true", help="tiny budgets that only check the pipeline runs")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument(
        "--serial", action="store_true", help="train the ablation after DVL instead of beside it on a second core"
    )
    add_config_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from crowdplan.evaluation.seeds import aggregate, seeds_table
    from crowdplan.pipeline import Pipeline

    if args.quick and not args.config:
        args.config = str(resources.files("crowdplan") / "configs" / "quick.toml")
    seeds = [int(x) for x in args.seeds.split(",")] if args.seeds else [args.seed]
    out = Path(args.out)
    for seed in seeds:
        folder = out / f"seed{seed}" if args.seeds else out
        resume = args.resume or (args.seeds is not None and (folder / "pipeline.json").is_file())
        cfg = config_from_args(args, [f"seed={seed}"])
        pipe = Pipeline(
            cfg,
            folder,
            resume=resume,
            overwrite=args.overwrite and not resume,
            episodes=args.episodes,
            progress=not args.quiet,
            parallel=not args.serial,
        )
        print(f"report: {pipe.run()}")
    if args.seeds:
        agg = aggregate([out / f"seed{s}" / "eval" / "summary.json" for s in seeds])
        (out / "seeds.json").write_text(json.dumps(agg, indent=2) + "\n")
        table = seeds_table(agg)
        (out / "seeds.md").write_text(f"# Mean ± std (min-max) over seeds {args.seeds}\n\n{table}\n")
        print(table)
    return 0
