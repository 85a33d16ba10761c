"""What an SB3 user pays per step: ``gym.make("crowdplan/CircleCrossing-v0")`` against ``CrowdWorld.step`` alone.

Usage::

    python benchmarks/bench_gym_step.py            # 7 repeats of 10000 steps (about half a minute)
    python benchmarks/bench_gym_step.py --quick    # 2 repeats of 2000 steps

Both run the same random action indices from a fixed seed on the default world
(5 ORCA humans who see the robot); the world alone is fed the velocities the env
would give those actions, computed outside the timed region, so the difference
is the env's own cost (action check, reward terms, outcome, observation, info,
Gymnasium's wrappers). Resets are not timed. The repeats alternate between the
two, and each figure is the best window of its repeats, because the machine is shared.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import crowdplan.envs  # noqa: E402, F401  (registers the ids)

TARGET_US = 30.0  # issue 19, item 4
WINDOW = 1000  # steps per timing window


def gym_windows(steps: int, seed: int) -> list[float]:
    """Seconds per step of ``env.step`` in windows of :data:`WINDOW` steps."""
    env = gym.make("crowdplan/CircleCrossing-v0")
    actions = np.random.default_rng(seed).integers(0, env.action_space.n, steps).tolist()
    env.reset(seed=seed)
    clock, out, spent = time.perf_counter, [], 0.0
    for i, a in enumerate(actions, 1):
        t0 = clock()
        _, _, terminated, truncated, _ = env.step(a)
        spent += clock() - t0
        if terminated or truncated:
            env.reset()
        if i % WINDOW == 0:
            out.append(spent / WINDOW)
            spent = 0.0
    return out


def world_windows(steps: int, seed: int) -> list[float]:
    """Seconds per ``CrowdWorld.step`` of the env's own world, given the velocities of the same actions."""
    env = gym.make("crowdplan/CircleCrossing-v0").unwrapped
    actions = np.random.default_rng(seed).integers(0, env.action_space.n, steps).tolist()
    env.reset(seed=seed)
    world, action_set = env._world, env.actions
    clock, out, spent = time.perf_counter, [], 0.0
    for i, a in enumerate(actions, 1):
        st = world.state
        vel = action_set.env_velocity(np.array([a]), st.robot_v_pref, st.robot_theta)
        t0 = clock()
        world.step(vel)
        spent += clock() - t0
        if world.done[0]:
            env.reset()
        if i % WINDOW == 0:
            out.append(spent / WINDOW)
            spent = 0.0
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="2 repeats of 2000 steps")
    parser.add_argument("--repeats", type=int, help="repeats of each (default 7, quick 2)")
    args = parser.parse_args(argv)
    repeats = args.repeats or (2 if args.quick else 7)
    steps = 2_000 if args.quick else 10_000
    env_s: list[float] = []
    world_s: list[float] = []
    for r in range(repeats):
        env_s += gym_windows(steps, r)
        world_s += world_windows(steps, r)
    gym_us, world_us = min(env_s) * 1e6, min(world_s) * 1e6
    print(f"5 ORCA humans, random actions, best {WINDOW}-step window of {repeats} x {steps} steps each")
    print("| path | us/step | median us/step |")
    print("|---|---|---|")
    print(f"| gym.make env.step | {gym_us:.1f} | {np.median(env_s) * 1e6:.1f} |")
    print(f"| CrowdWorld.step alone | {world_us:.1f} | {np.median(world_s) * 1e6:.1f} |")
    verdict = "PASS" if gym_us <= TARGET_US else "FAIL"
    print(f"env overhead {gym_us - world_us:.1f} us/step; target env step <= {TARGET_US:.0f} us: {verdict}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
