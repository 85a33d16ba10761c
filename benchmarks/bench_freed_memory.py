"""DVL and SARL learning with and without freed memory kept in the process (crowdplan/allocator.py).

Run: .venv/bin/python benchmarks/bench_freed_memory.py [--repeats 3] [--steps 50]

Each repeat trains a tiny run (20 demonstrations, 5 RL episodes) in a fresh process, then times
``optimise`` (its best of 5 rounds of ``--steps`` minibatches) and three greedy training episodes,
and counts the page faults of each. "kept" is what the trainers do (``setup_threads`` keeps freed
memory); "glibc defaults" turns it off. Fresh processes, because glibc's thresholds adapt to a
process's history: some processes stop faulting by themselves, so each row gives the best and the
worst process. Settings alternate. The machine is shared: say what ran beside when you quote a figure.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

CHILD = """
import json, resource, sys, tempfile, time
from crowdplan import allocator
if sys.argv[2] == "off":
    allocator.keep_freed_memory = lambda: False
from crowdplan.config import load_config
from crowdplan.training.dvl import DVLTrainer
over = ["dvl.il_episodes=20", "dvl.il_epochs=1", "dvl.rl_episodes=5", "dvl.validation_cases=0"]
if sys.argv[1] == "sarl":
    over += ["dvl.ensemble=1", "dvl.value_net=attention"]
steps = int(sys.argv[3])
faults = lambda: resource.getrusage(resource.RUSAGE_SELF).ru_minflt
with tempfile.TemporaryDirectory() as tmp:
    trainer = DVLTrainer(load_config(overrides=over), tmp, progress=False)
    trainer.train()
    best, f0 = float("inf"), faults()
    for _ in range(5):
        t0 = time.perf_counter()
        trainer.optimise(steps)
        best = min(best, (time.perf_counter() - t0) / steps)
    learn_faults = (faults() - f0) / (5 * steps)
    t0, f0 = time.perf_counter(), faults()
    for _ in range(3):
        trainer.act(0.0)
    act = (time.perf_counter() - t0) / 3
    print(json.dumps({"step_ms": best * 1e3, "step_faults": learn_faults, "episode_ms": act * 1e3,
                      "episode_faults": (faults() - f0) / 3}))
"""


def run(net: str, mode: str, steps: int) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, net, mode, str(steps)], capture_output=True, text=True)
    if out.returncode:
        raise SystemExit(f"bench_freed_memory: the {net} {mode} run failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=50, help="minibatches a timed round")
    args = ap.parse_args()
    print("| network | memory | learning ms/step, best / worst process | faults/step | acting ms/episode, best |")
    print("|---|---|---|---|---|")
    for net in ("sarl", "dvl"):
        runs: dict[str, list[dict]] = {"kept": [], "off": []}
        for _ in range(args.repeats):
            for mode in runs:
                runs[mode].append(run(net, mode, args.steps))
        for mode, label in (("off", "glibc defaults"), ("kept", "kept")):
            ms = sorted(r["step_ms"] for r in runs[mode])
            faults = sorted(r["step_faults"] for r in runs[mode])
            print(
                f"| {net} | {label} | {ms[0]:.2f} / {ms[-1]:.2f} | {faults[0]:.0f}-{faults[-1]:.0f} "
                f"| {min(r['episode_ms'] for r in runs[mode]):.0f} |"
            )


if __name__ == "__main__":
    main()
