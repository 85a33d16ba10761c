"""Wall time of one sweep run one task after another against the same sweep on Ray workers.

Usage::

    python benchmarks/bench_sweep.py                                  # examples/sweeps/quick.toml, 2 workers
    python benchmarks/bench_sweep.py examples/sweeps/table3.toml --workers 2 --repeats 1   # hours
    python benchmarks/bench_sweep.py --reproduce-seeds 0,1      # the issue's target: two full pipelines

Each run is a fresh ``crowdplan sweep FILE --out TMP/...`` process, ``--serial`` or
``--cpus W``, so the Ray figure includes starting Ray (several seconds), as a user
sees it. The issue's target is a parallel/serial ratio of at most 0.6 for two seeds
on two cores; it is only meaningful on a machine with W idle cores, so the load
average before and after each run is printed beside the times. The summaries of the
two ways are compared too (bit-identical apart from the decision times).
``--reproduce-seeds`` times ``crowdplan reproduce --seeds S --serial`` (one seed, then
the next, on one core) against ``crowdplan reproduce --seeds S --cpus W`` instead; it
runs the Ray way first, so a serial baseline is never the warmer of the two.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(what: list[str], out: Path, extra: list[str]) -> float:
    """Seconds of one ``crowdplan sweep`` (or ``reproduce``) process; a failure stops the benchmark with its output."""
    cmd = [sys.executable, "-m", "crowdplan.cli.main", *what, "--out", str(out), "--quiet", *extra]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        sys.exit(f"bench_sweep: {' '.join(cmd)} failed:\n{done.stderr.strip()[-2000:]}")
    return seconds


def summaries(root: Path) -> dict[str, dict]:
    """Every run's evaluation summary without the wall-clock decision times."""
    out = {}
    for f in sorted(root.rglob("eval/summary.json")):
        doc = json.loads(f.read_text())
        out[str(f.relative_to(root))] = {
            p: {k: v for k, v in s.items() if k != "decision_time_ms"} for p, s in doc.items()
        }
    return out


def load() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", nargs="?", default=str(ROOT / "examples" / "sweeps" / "quick.toml"))
    ap.add_argument("--workers", type=int, default=2, help="CPUs of the local Ray instance (default 2)")
    ap.add_argument("--repeats", type=int, default=1, help="runs of each way; the best is reported (default 1)")
    ap.add_argument("--reproduce-seeds", help="time `crowdplan reproduce --seeds THESE` instead of a sweep file")
    ap.add_argument("--reproduce-args", default="", help="more reproduce arguments, e.g. '--quick' (one string)")
    args = ap.parse_args()
    sweep = Path(args.sweep).resolve()
    what = ["sweep", str(sweep)]
    if args.reproduce_seeds:
        what = ["reproduce", "--seeds", args.reproduce_seeds, *shlex.split(args.reproduce_args)]
    ways = [("serial", ["--serial"]), ("ray", ["--cpus", str(args.workers)])]
    if args.reproduce_seeds:
        ways.reverse()
    times: dict[str, list[float]] = {"serial": [], "ray": []}
    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        for k in range(args.repeats):
            for way, extra in ways:
                before = load()
                seconds = run(what, Path(tmp) / f"{way}{k}", extra)
                times[way].append(seconds)
                print(f"{way} run {k + 1}: {seconds:.1f} s (load average {before} before, {load()} after)")
        same = summaries(Path(tmp) / "serial0") == summaries(Path(tmp) / "ray0")
    best = {way: min(t) for way, t in times.items()}
    print("| sweep | workers | serial (s) | Ray (s) | Ray / serial | same summaries |")
    print("|---|---|---|---|---|---|")
    name = sweep.relative_to(ROOT) if sweep.is_relative_to(ROOT) else sweep
    if args.reproduce_seeds:
        name = f"reproduce --seeds {args.reproduce_seeds} {args.reproduce_args}".strip()
    ratio = best["ray"] / best["serial"]
    print(f"| {name} | {args.workers} | {best['serial']:.1f} | {best['ray']:.1f} | {ratio:.2f} | {same} |")


if __name__ == "__main__":
    main()
