"""Decision latency per step of ORCA, DVL, SARL and A2CMP, and training cost per episode.

Run: .venv/bin/python benchmarks/bench_policies.py [--quick]

Decision latency is the wall-clock time of one ``policy.act`` on one observation (batch 1),
measured on real test-case states. Training cost runs a few RL episodes of each trainer
(DVL with 100 minibatches per episode, as configured by default) in a temporary folder.
Targets (issue 4): A2CMP < 0.1 ms, DVL < 1 ms per decision (CrowdNav's CADRL: 33 ms).
SARL is DVL's lookahead over an attention value network (shipped weights).
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np


def _states(cfg, n_cases: int):
    from crowdplan.policies.orca import OrcaPolicy
    from crowdplan.rollout import cases_for, run_episodes

    recs = run_episodes(cfg, OrcaPolicy(cfg.orca), cases_for("test", n_cases), np.random.default_rng(0))
    return [(r.robot[t : t + 1], r.humans[t : t + 1]) for r in recs for t in range(r.steps)]


def latency(policy, states, dt: float, repeats: int) -> float:
    from crowdplan.policies.base import Observation

    rng = np.random.default_rng(0)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for robot, humans in states:
            policy.act(Observation(robot, humans, dt), rng)
        best = min(best, (time.perf_counter() - t0) / len(states))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()

    from crowdplan.config import load_config
    from crowdplan.policies.registry import make_policy
    from crowdplan.training.common import setup_threads

    setup_threads(0)
    cfg = load_config()
    states = _states(cfg, 3 if args.quick else 10)
    rows = []
    targets = {"orca": None, "dvl": 1.0, "sarl": None, "a2cmp": 0.1, "a2cmp_attention": None, "straight": None}
    for name in targets:
        try:
            policy = make_policy(name, cfg)
        except Exception as err:  # no shipped weights yet: say so instead of failing
            rows.append((name, "n/a", "-", f"({err})"))
            continue
        ms = latency(policy, states, cfg.sim.time_step_s, 2 if args.quick else 5) * 1e3
        tgt = targets[name]
        rows.append((name, f"{ms:.3f}", f"< {tgt}" if tgt else "-", ("PASS" if ms < tgt else "FAIL") if tgt else ""))
    print(f"decision latency per step, batch 1, {len(states)} test-case states (best of repeats)")
    print(f"{'policy':<16} {'ms/step':>9} {'target':>8}  verdict")
    for r in rows:
        print(f"{r[0]:<16} {r[1]:>9} {r[2]:>8}  {r[3]}")

    from crowdplan.training.a2cmp import A2CMPTrainer
    from crowdplan.training.dvl import DVLTrainer

    n_eps = 10 if args.quick else 50
    with tempfile.TemporaryDirectory() as tmp:
        over = [
            "dvl.il_episodes=50",
            "dvl.il_epochs=1",
            f"dvl.rl_episodes={n_eps}",
            "dvl.validation_cases=0",
            "a2cmp.imitation=false",
            f"a2cmp.rl_episodes={n_eps}",
            "a2cmp.validation_cases=0",
        ]
        cfg_t = load_config(overrides=over)
        members, mirrored = cfg_t.dvl.ensemble, cfg_t.dvl.mirrored_training
        dvl_variants = {
            (f"dvl (ensemble of {members})" if members > 1 else "dvl") + (", mirrored" if mirrored else ""): [],
            ("dvl (not mirrored in training)" if mirrored else "dvl (mirrored)"): [
                f"dvl.mirror={'decide' if mirrored else 'train'}"
            ],
            **({"dvl (one MLP)": ["dvl.ensemble=1"]} if members > 1 else {}),
            "sarl": ["dvl.ensemble=1", "dvl.value_net=attention"],
        }
        per_episode = {}
        for label, extra in dvl_variants.items():
            tr = DVLTrainer(load_config(overrides=[*over, *extra]), f"{tmp}/{len(per_episode)}", progress=False)
            tr.imitation()
            t0 = time.perf_counter()
            tr.train()
            per_episode[label] = (time.perf_counter() - t0) / n_eps
        tr2 = A2CMPTrainer(cfg_t, f"{tmp}/a2", progress=False)
        t0 = time.perf_counter()
        tr2.train()
        a2_ep = (time.perf_counter() - t0) / n_eps
    print(f"\ntraining cost per RL episode ({n_eps} early episodes; early episodes run longer than late ones)")
    for label, sec in per_episode.items():
        batches = "100 minibatches of 100"
        print(f"{label:<30} {sec * 1e3:8.1f} ms/episode ({batches}) -> 10000 episodes ~ {sec * 1e4 / 60:.0f} min")
    print(
        f"{'a2cmp':<30} {a2_ep * 1e3:8.1f} ms/episode (1 minibatch of 100)     -> 10000 episodes ~ "
        f"{a2_ep * 1e4 / 60:.0f} min"
    )


if __name__ == "__main__":
    main()
