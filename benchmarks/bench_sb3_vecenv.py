"""SB3 stepping rate: ``DummyVecEnv`` of single envs vs ``CrowdNavSB3VecEnv`` (one batched world).

Usage::

    python benchmarks/bench_sb3_vecenv.py            # 1, 8 and 16 envs, about a minute
    python benchmarks/bench_sb3_vecenv.py --quick    # a few seconds, noisier

What is timed is ``VecEnv.step`` with uniformly random action indices (drawn
beforehand), autoresets included, on the default scene (5 ORCA humans, robot
visible): the raw rate SB3 sees before any network runs. The machine is shared,
so each figure is the best of several repeats; the two kinds alternate so a busy
spell hurts both alike.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, as in bench_env.py

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from crowdplan.envs.crowd_env import CrowdNavEnv  # noqa: E402
from crowdplan.envs.sb3_vec_env import CrowdNavSB3VecEnv  # noqa: E402


def make(kind: str, n_envs: int, overrides: list[str]):
    if kind == "dummy":
        return DummyVecEnv([lambda: CrowdNavEnv(overrides=overrides) for _ in range(n_envs)])
    return CrowdNavSB3VecEnv(n_envs, overrides=overrides)


def steps_per_s(venv, actions: np.ndarray) -> float:
    """Env steps (sub-env steps, so n_envs per call) per second over the pre-drawn actions."""
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    return actions.size / (time.perf_counter() - t0)


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    p.add_argument("--envs", default="1,8,16", help="comma-separated numbers of envs")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE")
    args = p.parse_args(argv)
    total, repeats = (800, 2) if args.quick else (4000, 5)  # sub-env steps per timing window
    rows = []
    print(f"{platform.processor() or platform.machine()}, python {platform.python_version()}; best of {repeats}")
    print(f"{'envs':>4}  {'DummyVecEnv':>12}  {'adapter':>12}  {'speed-up':>8}   (env steps/s)")
    for n in (int(x) for x in args.envs.split(",")):
        envs = {kind: make(kind, n, args.overrides) for kind in ("dummy", "crowdplan")}
        rng = np.random.default_rng(0)
        best = dict.fromkeys(envs, 0.0)
        for venv in envs.values():
            venv.seed(0)
            venv.reset()
            steps_per_s(venv, rng.integers(0, 81, (20, n)))  # warm-up
        for _ in range(repeats):
            actions = rng.integers(0, 81, (max(1, total // n), n))
            for kind, venv in envs.items():
                best[kind] = max(best[kind], steps_per_s(venv, actions))
        row = {"envs": n, "dummy": best["dummy"], "adapter": best["crowdplan"]}
        rows.append(row)
        print(f"{n:>4}  {row['dummy']:>12,.0f}  {row['adapter']:>12,.0f}  {row['adapter'] / row['dummy']:>7.2f}x")
    return rows


if __name__ == "__main__":
    main()
