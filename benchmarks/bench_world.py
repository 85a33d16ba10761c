"""Cost of the [world] options: drawing an episode and stepping it, per scene and crowd (issue 17).

Usage::

    python benchmarks/bench_world.py           # 40 episodes per world (about a minute)
    python benchmarks/bench_world.py --quick   # 8 per world, noisier

The robot drives straight at its goal (no policy time) in a one-slot world, as
the Gymnasium env runs; episodes end as they end (collisions included). Draw
time is ``sample_episode`` (placement, validation and routes); step time is
``CrowdWorld.step``. The machine is shared, so figures are indicative.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from crowdplan.config import OrcaConfig, SimConfig, WorldConfig  # noqa: E402
from crowdplan.scenarios import case_rng, sample_episode  # noqa: E402
from crowdplan.sim import CrowdWorld  # noqa: E402

MIX = {"human_models": ("orca", "social_force", "constant_velocity", "standing"), "model_shares": (0.25,) * 4}
WORLDS = {
    "open ORCA (the paper's path)": WorldConfig(),
    "open social force": WorldConfig(human_models=("social_force",), model_shares=(1.0,)),
    "open mix": WorldConfig(**MIX),
    "corridor ORCA": WorldConfig(scene="corridor"),
    "room mix": WorldConfig(scene="room", **MIX),
    "random_obstacles mix": WorldConfig(scene="random_obstacles", **MIX),
}


def measure(world_cfg: WorldConfig, sim: SimConfig, episodes: int) -> tuple[float, float]:
    """Mean draw time per episode (ms) and mean step time (ms)."""
    world = CrowdWorld(sim, OrcaConfig(), 1, world_cfg)
    draw_s = step_s = 0.0
    steps = 0
    for i in range(episodes):
        t0 = time.perf_counter()
        spec = sample_episode(case_rng("test", i), sim, "test", world_cfg)
        draw_s += time.perf_counter() - t0
        world.reset(0, spec)
        while not world.done[0]:
            delta = world.state.robot_goal[0] - world.state.robot_pos[0]
            dist = float(np.linalg.norm(delta))
            vel = delta / dist * min(1.0, dist / sim.time_step_s)
            t0 = time.perf_counter()
            world.step(vel[None])
            step_s += time.perf_counter() - t0
            steps += 1
    return 1e3 * draw_s / episodes, 1e3 * step_s / max(steps, 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="8 episodes per world")
    parser.add_argument("--humans", type=int, default=5)
    args = parser.parse_args()
    episodes = 8 if args.quick else 40
    sim = SimConfig(n_humans=args.humans)
    print(f"{args.humans} humans, {episodes} test cases per world, one slot")
    print(f"{'world':<32} {'draw ms/episode':>16} {'step ms':>9}")
    for name, world_cfg in WORLDS.items():
        draw_ms, step_ms = measure(world_cfg, sim, episodes)
        print(f"{name:<32} {draw_ms:>16.2f} {step_ms:>9.3f}")


if __name__ == "__main__":
    main()
