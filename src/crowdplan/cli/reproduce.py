"""``crowdplan reproduce``: the whole paper pipeline into one folder, resumable."""

from __future__ import annotations

import argparse
import json
import tomllib
from importlib import resources

from crowdplan.cli.common import (
    add_config_args,
    config_from_args,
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
        help="comma-separated seeds: one full run per seed in OUT/seed<k>, then mean and spread",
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
        "--serial", action="store_true", help="train the ablation after DVL instead of beside it on a second core"
    )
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

    from crowdplan.evaluation.seeds import aggregate, seeds_table
    from crowdplan.paths import check_output_dir
    from crowdplan.pipeline import Pipeline, check_resumable

    if args.resume:
        refuse_settings_on_resume(args, args.out, ("seed", "episodes", "quick"))
    seeds = args.seeds or [args.seed or 0]
    out = Path(args.out)
    if args.seeds:
        check_output_dir(out, "--out folder")  # seeds.json and seeds.md go there at the end
    base = quick_overrides() if args.quick else []
    plans = []
    for seed in seeds:
        folder = out / f"seed{seed}" if args.seeds else out
        resume = args.resume or (args.seeds is not None and (folder / "pipeline.json").is_file())
        cfg = config_from_args(args, [*base, f"seed={seed}"])
        episodes = args.episodes if args.episodes is not None else cfg.eval.episodes
        if resume and not args.resume:  # a seed of --seeds run before: it must match what is asked now
            check_resumable(folder, cfg, episodes)
        plans.append((folder, resume, cfg, episodes))
    for folder, resume, cfg, episodes in plans:
        pipe = Pipeline(
            cfg,
            folder,
            resume=resume,
            overwrite=args.overwrite and not resume,
            episodes=episodes,
            progress=not args.quiet,
            parallel=not args.serial,
            **({"report_animations": 1, "report_frames": 30} if args.quick else {}),
        )
        print(f"report: {pipe.run()}")
    if args.seeds:
        agg = aggregate([out / f"seed{s}" / "eval" / "summary.json" for s in seeds])
        (out / "seeds.json").write_text(json.dumps(agg, indent=2) + "\n")
        table = seeds_table(agg)
        (out / "seeds.md").write_text(f"# Mean ± std (min-max) over seeds {','.join(map(str, seeds))}\n\n{table}\n")
        print(table)
    return 0
