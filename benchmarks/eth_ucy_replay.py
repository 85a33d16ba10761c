"""Planners among recorded pedestrians: each ETH/UCY file of a folder replayed around the robot's crossing.

Usage::

    python benchmarks/eth_ucy_replay.py --data DIR                  # every *.txt in DIR, 10 walkers, 100 cases
    python benchmarks/eth_ucy_replay.py --data DIR --humans 20 --policies orca,a2cmp_robust,a2cmp_robust+shield
    python benchmarks/eth_ucy_replay.py --data DIR --scene          # each recording as it happened
    python benchmarks/eth_ucy_replay.py --data DIR --scene --set sim.kinematics=unicycle --policies orca,a2cmp_robust

crowdplan ships no recorded data (the ETH and UCY recordings have their own terms); bring the
files in the common ``frame id x y`` text form (Social-GAN's and Trajectron++'s ``raw`` folders use
it). Each file is one column of the table: the robot crosses the circle as in the paper's protocol
while ``--humans`` walkers of the file replay their tracks (``world.human_models = ["replay"]``),
each from a random frame on, with ``world.tracks_centre = true`` so that the recording's area is
centred on the crossing. Replayed walkers ignore the robot. A policy named ``P+shield`` runs behind
the safety shield. Prints one Markdown row per policy: success (collision, timeout).

With ``--scene`` each episode replays a window of the recording as it happened
(``world.tracks_mode = "scene"``): from a random frame with someone in view, every pedestrian at
its own time, coming and leaving as recorded, so the crowd is the recording's at that moment (a
handful to dozens of people). ``--humans`` is then the most slots a window may fill (default 80,
more than any of the five common files has at once).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import hashlib  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

from crowdplan.config import load_config  # noqa: E402
from crowdplan.errors import CrowdplanError  # noqa: E402
from crowdplan.evaluation.runner import evaluate  # noqa: E402
from crowdplan.policies.registry import make_policy  # noqa: E402

POLICIES = "straight,orca,dvl,sarl,a2cmp,a2cmp_attention,a2cmp_robust,a2cmp_robust+shield"


def replay_overrides(path: Path, humans: int, scene: bool = False) -> list[str]:
    """The settings of one column: ``humans`` walkers (or slots of a scene) of ``path``, centred on the crossing."""
    return [
        f"sim.n_humans={humans}",
        'world.human_models=["replay"]',
        "world.model_shares=[1]",
        f"world.tracks_file={str(path.resolve())!r}".replace("'", '"'),
        "world.tracks_centre=true",
        f'world.tracks_mode="{"scene" if scene else "walkers"}"',
    ]


def _positive(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return int(text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="folder of ETH/UCY text files (frame id x y)")
    ap.add_argument("--humans", type=_positive, help="replayed walkers per episode (default 10; --scene: slots, 80)")
    ap.add_argument("--scene", action="store_true", help="replay each recording as it happened (people come and go)")
    ap.add_argument("--episodes", type=int, default=100, help="test cases per file (default 100)")
    ap.add_argument("--policies", default=POLICIES, help=f"comma-separated (default {POLICIES})")
    ap.add_argument("--md", help="also write the table to this Markdown file")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="one more setting for every column, e.g. sim.kinematics=unicycle (repeatable)",
    )
    args = ap.parse_args(argv)
    if args.humans is None:
        args.humans = 80 if args.scene else 10
    files = sorted(Path(args.data).glob("*.txt"))
    if not files:
        print(f"eth_ucy_replay: no *.txt file in {args.data!r}; pass --data a folder of ETH/UCY files", file=sys.stderr)
        return 2
    if args.md and not os.access(Path(args.md).resolve().parent, os.W_OK):  # before the runs, not after
        print(f"eth_ucy_replay: cannot write {args.md!r}; pass --md a file in a writable folder", file=sys.stderr)
        return 2
    rows = []
    try:
        for spec in args.policies.split(","):
            name, shield = spec.removesuffix("+shield"), spec.endswith("+shield")
            cells = []
            for path in files:
                cfg = load_config(None, [*replay_overrides(path, args.humans, args.scene), *args.set])
                policy = make_policy(name, cfg, crowd="nearest", shield=shield)
                s = evaluate(cfg, policy, args.episodes, "test", batch_size=10).summary
                cells.append((s["success_rate"], s["collision_rate"], s["timeout_rate"]))
                print(f"{spec} {path.stem}: {cells[-1][0]:.2f}", file=sys.stderr, flush=True)
            rows.append((spec, cells))
    except CrowdplanError as err:
        print(f"eth_ucy_replay: {err}", file=sys.stderr)
        return 2
    digests = ", ".join(f"`{p.name}` (sha256 {hashlib.sha256(p.read_bytes()).hexdigest()[:12]})" for p in files)
    lines = [
        (
            f"Each recording as it happened, at most {args.humans} pedestrians a window"
            if args.scene
            else f"{args.humans} replayed walkers"
        )
        + "".join(f", `{setting}`" for setting in args.set)
        + f", {args.episodes} test cases per file; success (collision, timeout)",
        "",
        f"Files: {digests}.",
        "",
        "| policy | " + " | ".join(p.stem for p in files) + " | mean success |",
        "|---" * (len(files) + 2) + "|",
    ]
    for spec, cells in rows:
        mean = sum(c[0] for c in cells) / len(cells)
        body = " | ".join(f"{c[0]:.2f} ({c[1]:.2f}, {c[2]:.2f})" for c in cells)
        lines.append(f"| {spec} | {body} | {mean:.3f} |")
    print("\n".join(lines))
    if args.md:
        given = list(argv if argv is not None else sys.argv[1:])
        given = [
            "DIR" if i and given[i - 1] == "--data" else "--data=DIR" if a.startswith("--data=") else a
            for i, a in enumerate(given)
        ]  # the local folder stays out of the file; the digests say which files it held
        command = "python benchmarks/eth_ucy_replay.py " + " ".join(given)
        try:
            Path(args.md).write_text(f"<!-- Generated by `{command}`; do not edit. -->\n\n" + "\n".join(lines) + "\n")
        except OSError as err:  # the table is printed above, so nothing is lost
            print(f"eth_ucy_replay: cannot write {args.md!r} ({err.strerror}); the table is above", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
