"""``crowdplan render``: trajectory figures, scenario figures and animations of test cases.

Episodes come either from running a policy now (``--policy``) or from a saved
records file (``--records``); the figures are drawn from the records either way.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from crowdplan.cli.common import (
    add_config_args,
    config_from_args,
    dpi_int,
    non_negative_int,
    policy_help,
    positive_float,
    positive_int,
)
from crowdplan.errors import CrowdplanError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="draw trajectories (paper Fig. 5), scenarios (Figs. 1, 3) or animations")
    p.add_argument(
        "--policy",
        default="orca",
        help=f"{policy_help()}; ignored with --records",
    )
    p.add_argument("--model", help="run folder, checkpoint or name of shipped weights (default: the shipped weights)")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--case", type=non_negative_int, help="the case index to draw (default 0, or the first record)")
    which.add_argument("--cases", help="several cases for a grid, e.g. 0,1,2,3 (or 'all' with --records)")
    p.add_argument("--phase", default="test", choices=("test", "val", "train"), help="case set (default test)")
    p.add_argument("--records", help="draw from this records file (crowdplan evaluate --records) instead of running")
    p.add_argument("--out", help="figure to write (.png, .pdf, .svg)")
    p.add_argument("--scenario-figure", action="store_true", help="--out shows starts and goals, not trajectories")
    p.add_argument("--animate", metavar="FILE", help="animation to write (.gif or .mp4); one per case with several")
    p.add_argument(
        "--overlay",
        default="auto",
        choices=("auto", "none", "action_values", "action_probs"),
        help="action heat map: auto, none, action_values or action_probs",
    )
    p.add_argument(
        "--label-every", type=non_negative_int, default=4, help="time labels every this many steps (0: none)"
    )
    p.add_argument("--dpi", type=dpi_int, default=100, help="resolution of figures and frames")
    p.add_argument("--fps", type=positive_float, help="animation frames per second (default: real time)")
    p.add_argument("--stride", type=positive_int, default=1, help="animate every this many steps")
    p.add_argument("--sample", action="store_true", help="sample actions from the policy instead of greedy (A2CMP)")
    p.add_argument("--save-records", metavar="FILE", help="also save the episodes run here (.npz)")
    add_config_args(p)
    p.set_defaults(func=run)


def _indices(args: argparse.Namespace) -> list[int] | None:
    """Case indices asked for; None means 'all' (records only)."""
    if args.cases is None:
        return [args.case] if args.case is not None else []
    if args.cases.strip() == "all":
        return None
    try:
        cases = [int(c) for c in args.cases.split(",") if c.strip()]
    except ValueError:
        cases = [-1]
    if not cases or min(cases) < 0:
        raise CrowdplanError(f"--cases {args.cases[:40]!r}: give comma-separated case numbers, e.g. 0,1,2,3")
    return cases


def _episodes(args: argparse.Namespace):
    """(records, cfg) for the requested cases, from the file or by running the policy."""
    wanted = _indices(args)
    if args.records:
        from crowdplan.records import load_records

        records, cfg = load_records(args.records)
        if wanted is None:
            return records, cfg
        if not wanted:
            return records[:1], cfg
        by_index = {r.case.index: r for r in records}
        missing = [i for i in wanted if i not in by_index]
        if missing:
            raise CrowdplanError(
                f"{args.records} has no case {missing[0]}; it holds cases "
                f"{min(by_index)}..{max(by_index)} ({len(records)} episodes)"
            )
        return [by_index[i] for i in wanted], cfg
    if wanted is None:
        raise CrowdplanError("--cases all needs --records FILE; otherwise list the cases, e.g. --cases 0,1,2,3")
    import numpy as np
    from tqdm import tqdm

    from crowdplan.policies.registry import make_policy
    from crowdplan.rollout import Case, run_episodes

    cfg = config_from_args(args)
    policy = make_policy(args.policy, cfg, args.model, mode="sample" if args.sample else "greedy")
    cases = [Case(args.phase, i) for i in (wanted or [0])]
    with tqdm(total=len(cases), desc=f"run {args.policy}", unit="ep", leave=False, disable=len(cases) < 4) as bar:
        records = run_episodes(cfg, policy, cases, np.random.default_rng(0), on_episode=lambda _r: bar.update(1))
    if args.save_records:
        from crowdplan.records import save_records

        save_records(records, Path(args.save_records), cfg)
    return records, cfg


def check_outputs(args: argparse.Namespace) -> None:
    """Check every file this command will write before any episode runs."""
    from crowdplan.paths import ANIMATION_SUFFIXES, FIGURE_SUFFIXES, check_output_file

    if not (args.out or args.animate):
        raise CrowdplanError("nothing to write: pass --out FIGURE.png and/or --animate FILE.gif")
    if args.out:
        check_output_file(args.out, "--out figure", FIGURE_SUFFIXES)
    if args.animate:
        check_output_file(args.animate, "--animate file", ANIMATION_SUFFIXES)
    if args.save_records:
        check_output_file(args.save_records, "--save-records file")


def run(args: argparse.Namespace) -> int:
    check_outputs(args)
    records, cfg = _episodes(args)
    if args.out:
        if args.scenario_figure:
            from crowdplan.visualization.scenario import scenario_figure, scenario_grid

            if len(records) == 1:
                scenario_figure(records[0], args.out, scenario=cfg.sim.scenario, dpi=args.dpi)
            else:
                scenario_grid(records, args.out, scenario=cfg.sim.scenario, dpi=args.dpi)
        else:
            from crowdplan.visualization.trajectories import trajectory_figure, trajectory_grid

            if len(records) == 1:
                trajectory_figure(records[0], args.out, dpi=args.dpi, label_every=args.label_every)
            else:
                trajectory_grid(records, args.out, dpi=args.dpi, label_every=args.label_every, progress=True)
        print(f"wrote {args.out}")
    if args.animate:
        from crowdplan.envs.actions import ActionSet
        from crowdplan.visualization.video import save_animation

        target = Path(args.animate)
        who = Path(args.records).stem.removeprefix("records_") if args.records else args.policy
        for rec in records:
            many = len(records) > 1
            path = target.with_name(f"{target.stem}_case{rec.case.index}{target.suffix}") if many else target
            written = save_animation(
                rec,
                path,
                fps=args.fps,
                dpi=args.dpi,
                stride=args.stride,
                overlay=args.overlay,
                actions=ActionSet(cfg.actions, cfg.sim),
                title=f"{who}: {rec.case.phase} case {rec.case.index}",
            )
            print(f"wrote {written}")
    return 0
