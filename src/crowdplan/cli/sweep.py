"""``crowdplan sweep SWEEP.toml``: seeds x config overrides, trained, evaluated and aggregated on Ray."""

from __future__ import annotations

import argparse
from pathlib import Path

from crowdplan.cli.common import int_in


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="train DVL -> A2CMP, evaluate and aggregate over seeds and config overrides, as Ray tasks",
    )
    p.add_argument("sweep", help="sweep file (TOML; see docs/distributed.md)")
    p.add_argument("--out", help="sweep folder, on a path every node shares (default runs/<sweep file name>)")
    p.add_argument(
        "--resume", action="store_true", help="continue a stopped sweep in --out; finished tasks are skipped"
    )
    p.add_argument("--address", help="Ray cluster to run on (e.g. ray://head:10001 or auto); default: start one here")
    p.add_argument("--cpus", type=int_in(1, 4096), help="CPUs of the local Ray instance (default: all cores)")
    p.add_argument("--serial", action="store_true", help="run the tasks one after another in this process (no Ray)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from crowdplan.distributed.spec import load_sweep
    from crowdplan.distributed.sweep import SweepError, run_sweep

    if args.serial and (args.address or args.cpus):
        raise SweepError("--serial runs in this process; drop --address and --cpus, or drop --serial")
    if args.address and args.cpus:
        raise SweepError("--cpus sizes a local Ray instance; a cluster at --address brings its own CPUs")
    if not args.serial:
        from crowdplan.distributed.ray_env import check_reachable, import_ray

        import_ray()  # before any folder is made: a missing extra is a one-line error
        if args.address:
            check_reachable(args.address)
    spec = load_sweep(args.sweep)
    out = Path(args.out or f"runs/{Path(args.sweep).stem}")
    say = None if args.quiet else (lambda msg: print(f"[sweep] {msg}", flush=True))
    result = run_sweep(
        spec, out, resume=args.resume, serial=args.serial, address=args.address, num_cpus=args.cpus, say=say
    )
    print(Path(result["results_md"]).read_text())
    print(f"results: {result['results_md']}")
    return 0
