"""``crowdplan demo``: the shipped ORCA, DVL and A2CMP on 100 test cases, Table 3, a figure and an animation."""

from __future__ import annotations

import argparse
import json
import time

from crowdplan.cli.common import add_config_args, config_from_args, non_negative_int, positive_int


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="evaluate the shipped models on 100 test cases; write a figure and an animation")
    p.add_argument("--episodes", type=positive_int, default=100, help="test cases per policy (default 100)")
    p.add_argument("--out", default="outputs/demo", help="folder for the table, figure and animation")
    p.add_argument("--case", type=non_negative_int, help="test case to draw and animate (default: first A2CMP success)")
    add_config_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from crowdplan.evaluation.runner import evaluate
    from crowdplan.evaluation.table import table3
    from crowdplan.paths import check_output_dir
    from crowdplan.policies.registry import make_policy
    from crowdplan.records import save_records
    from crowdplan.types import Outcome
    from crowdplan.visualization.trajectories import trajectory_grid
    from crowdplan.visualization.video import save_animation

    t0 = time.perf_counter()
    out = check_output_dir(args.out, "--out folder")
    cfg = config_from_args(args)
    out.mkdir(parents=True, exist_ok=True)
    summaries, records = {}, {}
    for name in ("orca", "straight", "dvl", "a2cmp"):
        res = evaluate(cfg, make_policy(name, cfg), args.episodes, "test", progress=True)
        summaries[name], records[name] = res.summary, res.records
        save_records(res.records, out / f"records_{name}.npz", cfg)
    table = table3(summaries)
    print(
        f"\nTable 3 on {args.episodes} test cases (robot {'visible' if cfg.sim.robot_visible else 'invisible'}, "
        f"{cfg.sim.n_humans} humans), beside the paper's numbers:\n"
    )
    print(table)
    (out / "table3.md").write_text(table3(summaries, markdown=True) + "\n")
    (out / "summary.json").write_text(json.dumps(summaries, indent=2) + "\n")
    a2 = records["a2cmp"]
    if args.case is not None:
        idx = next((i for i, r in enumerate(a2) if r.case.index == args.case), None)
        if idx is None:
            from crowdplan.errors import CrowdplanError

            raise CrowdplanError(
                f"--case {args.case} is not among the {args.episodes} evaluated cases; raise --episodes"
            )
    else:
        idx = next((i for i, r in enumerate(a2) if r.outcome is Outcome.SUCCESS), 0)
    trajectory_grid(
        [records[n][idx] for n in ("orca", "dvl", "a2cmp")],
        out / "trajectories.png",
        titles=[f"{n.upper()} - test case {a2[idx].case.index}" for n in ("orca", "dvl", "a2cmp")],
    )
    from crowdplan.envs.actions import ActionSet

    anim = save_animation(a2[idx], out / "a2cmp.gif", actions=ActionSet(cfg.actions, cfg.sim))
    print(f"\nwrote {out / 'table3.md'}, {out / 'trajectories.png'}, {anim}  ({time.perf_counter() - t0:.0f} s)")
    return 0
