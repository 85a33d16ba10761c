"""Simulator throughput: env steps per second, 5 vs 20 ORCA humans, and ORCA robot decision latency.

Usage::

    python benchmarks/bench_env.py           # full run (about a minute)
    python benchmarks/bench_env.py --quick   # a few seconds, noisier

What is timed is ``CrowdWorld.step`` alone: the robot "policy" is a fixed
velocity per episode (straight at its goal at v_pref) so no policy time is
included, the humans are ORCA agents that see the robot (the paper's setting),
and every slot that finishes is reset at once from a pool of pre-drawn
episodes (resets are not timed; their cost per episode is printed apart).
The machine is shared, so each figure is the best of several repeats.
Targets are the issue's, for a 2-core machine, one core.
"""

from __future__ import annotations

import os

# One core: keep numpy's thread pools out of the measurement (set before numpy is imported).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402
import pyrvo  # noqa: E402

from crowdplan.config import Config, OrcaConfig, SimConfig  # noqa: E402
from crowdplan.policies.base import Observation  # noqa: E402
from crowdplan.policies.orca import OrcaPolicy  # noqa: E402
from crowdplan.scenarios import case_rng, sample_episode  # noqa: E402
from crowdplan.sim import CrowdWorld  # noqa: E402
from crowdplan.sim.state import EpisodeSpec  # noqa: E402

TARGET_SINGLE_STEP_US = 50.0  # single env, 5 ORCA humans
TARGET_BATCHED_STEPS_PER_S = 60_000.0  # batched, 5 ORCA humans, one core
TARGET_RATIO_20_TO_5 = 4.0  # cost of a 20-human step relative to a 5-human step
WINDOW = 2000  # env-steps per timing window; the machine is shared, so the best window is reported


def sim_config(n_humans: int) -> SimConfig:
    """The paper's world with ``n_humans`` ORCA humans; 20 humans fit on the default 4 m circle."""
    return replace(Config().sim, n_humans=n_humans, robot_visible=True, human_policy="orca")


def episode_pool(cfg: SimConfig, count: int) -> list[EpisodeSpec]:
    """Pre-drawn training episodes (random robot start on the circle), so sampling is not timed."""
    return [sample_episode(case_rng("train", i), cfg, "train") for i in range(count)]


def goal_velocity(spec: EpisodeSpec) -> np.ndarray:
    """The benchmark's robot policy: straight at the goal at v_pref, fixed for the episode."""
    delta = spec.robot_goal - spec.robot_pos
    return delta / np.linalg.norm(delta) * spec.robot_v_pref


def time_steps(cfg: SimConfig, batch_size: int, env_steps: int, pool: list[EpisodeSpec]) -> tuple[list[float], float]:
    """Run about ``env_steps`` env-steps in windows of about :data:`WINDOW` env-steps.

    Returns the seconds per env-step spent in ``step`` in each window, and the seconds per reset.
    """
    world = CrowdWorld(cfg, OrcaConfig(), batch_size)
    vel = np.zeros((batch_size, 2))
    next_spec = 0

    def reset(slot: int) -> None:
        nonlocal next_spec
        spec = pool[next_spec % len(pool)]
        next_spec += 1
        world.reset(slot, spec)
        vel[slot] = goal_velocity(spec)

    for slot in range(batch_size):
        reset(slot)
    calls_per_window = max(1, WINDOW // batch_size)
    windows = max(1, env_steps // (calls_per_window * batch_size))
    per_step: list[float] = []
    reset_s, resets = 0.0, 0
    clock = time.perf_counter
    for _ in range(windows):
        step_s = 0.0
        for _ in range(calls_per_window):
            t0 = clock()
            world.step(vel)
            step_s += clock() - t0
            done = np.flatnonzero(world.done)
            if done.size:
                t0 = clock()
                for slot in done.tolist():
                    reset(slot)
                reset_s += clock() - t0
                resets += done.size
        per_step.append(step_s / (calls_per_window * batch_size))
    return per_step, reset_s / max(resets, 1)


def measure(cfg: SimConfig, batch_size: int, env_steps: int, repeats: int, pool) -> tuple[float, float, float]:
    """Best and median seconds per env-step over all windows of all repeats, and the best reset time."""
    windows: list[float] = []
    reset_s = np.inf
    for _ in range(repeats):
        per_step, r = time_steps(cfg, batch_size, env_steps, pool)
        windows += per_step
        reset_s = min(reset_s, r)
    return min(windows), float(np.median(windows)), reset_s


def orca_latency(n_humans: int, decisions: int, repeats: int) -> float:
    """Seconds per ``OrcaPolicy.act`` on one observation (B = 1), best of ``repeats``."""
    cfg = sim_config(n_humans)
    world = CrowdWorld(cfg, OrcaConfig(), 1)
    policy = OrcaPolicy(OrcaConfig())
    observations = []
    for i in range(16):
        world.reset(0, sample_episode(case_rng("test", i), cfg, "test"))
        for _ in range(3):  # a few steps in, so humans are moving
            world.step(np.zeros((1, 2)))
        observations.append(Observation(world.state.robot_full(), world.state.humans_observable(), cfg.time_step_s))
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(decisions):
            policy.act(observations[k % len(observations)])
        best = min(best, (time.perf_counter() - t0) / decisions)
    return best


def rvo_do_step_us(n_humans: int, env_steps: int) -> float:
    """Mean microseconds inside RVO2's ``do_step`` per env-step (B = 1): the part no Python change can touch."""
    cfg = sim_config(n_humans)
    pool = episode_pool(cfg, 64)
    original = pyrvo.RVOSimulator.do_step
    spent = [0.0, 0]

    def timed(sim: pyrvo.RVOSimulator) -> None:
        t0 = time.perf_counter()
        original(sim)
        spent[0] += time.perf_counter() - t0
        spent[1] += 1

    pyrvo.RVOSimulator.do_step = timed  # the world binds do_step at reset, so patch before it is built
    try:
        time_steps(cfg, 1, env_steps, pool)
    finally:
        pyrvo.RVOSimulator.do_step = original
    return spent[0] / max(spent[1], 1) * 1e6


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats (a few seconds, noisier)")
    parser.add_argument("--repeats", type=int, help="runs per measurement (default 5, quick 2)")
    args = parser.parse_args(argv)
    repeats = args.repeats or (2 if args.quick else 5)
    env_steps = 4_000 if args.quick else 20_000
    batches = (1, 16, 64, 256)

    print(
        f"crowdplan env benchmark  (Python {platform.python_version()}, numpy {np.__version__}, "
        f"{os.cpu_count()} cpus, {repeats} runs of ~{env_steps} env-steps)"
    )
    print("robot visible, ORCA humans, fixed robot velocities, time inside CrowdWorld.step only;")
    print(f"best {WINDOW}-env-step window (the machine is shared), median window beside it\n")
    results: dict[tuple[int, int], tuple[float, float, float]] = {}
    for n in (5, 20):
        cfg = sim_config(n)
        pool = episode_pool(cfg, 64)
        for b in batches:
            results[n, b] = measure(cfg, b, env_steps, repeats, pool)

    head = f"{'humans':>6}  {'B':>4}  {'us/env-step':>11}  {'env-steps/s':>11}  {'median us':>9}  {'reset us/ep':>11}"
    print(head)
    print("-" * len(head))
    for (n, b), (best_s, median_s, reset_s) in results.items():
        print(
            f"{n:>6}  {b:>4}  {best_s * 1e6:>11.1f}  {1.0 / best_s:>11,.0f}  {median_s * 1e6:>9.1f}  "
            f"{reset_s * 1e6:>11.1f}"
        )

    lat5 = orca_latency(5, 500 if args.quick else 3000, repeats)
    lat20 = orca_latency(20, 200 if args.quick else 1000, repeats)
    print(
        f"\nORCA robot decision latency (OrcaPolicy.act, one observation): "
        f"{lat5 * 1e6:.1f} us with 5 humans, {lat20 * 1e6:.1f} us with 20 humans"
    )
    rvo5, rvo20 = rvo_do_step_us(5, env_steps // 2), rvo_do_step_us(20, env_steps // 4)
    print(
        f"RVO2 do_step alone (C++, per env-step): {rvo5:.1f} us with 5 humans, {rvo20:.1f} us with 20 "
        f"({rvo20 / rvo5:.1f} x)"
    )

    single = results[5, 1][0] * 1e6
    best_b = max(batches, key=lambda b: 1.0 / results[5, b][0])
    batched = 1.0 / results[5, best_b][0]
    ratio_single = results[20, 1][0] / results[5, 1][0]
    ratio_single_median = results[20, 1][1] / results[5, 1][1]
    ratio_batched = results[20, best_b][0] / results[5, best_b][0]
    rows = [
        (
            "single-env step, 5 humans",
            f"{single:.1f} us",
            f"<= {TARGET_SINGLE_STEP_US:.0f} us",
            single <= TARGET_SINGLE_STEP_US,
        ),
        (
            f"batched, 5 humans, B={best_b}",
            f"{batched:,.0f} steps/s",
            f">= {TARGET_BATCHED_STEPS_PER_S:,.0f} steps/s",
            batched >= TARGET_BATCHED_STEPS_PER_S,
        ),
        (
            "20- / 5-human step, single env",
            f"{ratio_single:.2f} x",
            f"<= {TARGET_RATIO_20_TO_5:.0f} x",
            ratio_single <= TARGET_RATIO_20_TO_5,
        ),
    ]
    print("\ntargets (2-core machine, one core)")
    for name, value, target, ok in rows:
        print(f"  {name:<32} {value:>16}   target {target:<20} {verdict(ok)}")
    print(
        f"  (median windows give {ratio_single_median:.2f} x for the single-env ratio; batched, B={best_b}, it is "
        f"{ratio_batched:.2f} x,\n   tending to RVO2's own {rvo20 / rvo5:.1f} x as the per-step Python overhead is "
        "shared out)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
