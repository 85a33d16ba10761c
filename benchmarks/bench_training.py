"""Where training and deciding take their time: DVL, SARL and A2CMP beside CrowdNav's figures.

Run: .venv/bin/python benchmarks/bench_training.py [--quick] [--repeats 5] [--episodes 20]

One table, one row per algorithm:
- IL epoch: one imitation epoch over 10,000 samples (minibatches of the config's size);
- RL episode: one early RL episode of the default schedule, split into acting (the
  episode and storing it) and learning (the minibatches that follow it). The trainer's
  own ``optimise`` is timed, so the figures follow the code as it changes; the
  ``--workers 2`` row steps the ensemble's last member in a second process;
- decision: one ``act`` at batch 1 on test-case states, with the shipped weights.

Every figure is the best of ``--repeats`` runs, because the machine is shared: the
least-disturbed run is the closest to the code's own cost. CrowdNav's figures are
those measured on this machine's kind (docs/benchmarks, /work/shared/REFERENCE.md):
CADRL 0.78-0.90 s and SARL 3.5 s per RL episode (100 minibatches), decisions 33-36 ms
and 43-69 ms. Early episodes run longer than late ones, so an RL-episode figure times
10,000 overstates a full run.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_policies import _states, latency  # noqa: E402

IL_SAMPLES = 10_000
CROWDNAV = {  # (RL episode, decision), as measured on this machine's kind
    "dvl": ("CADRL 0.78-0.90 s", "CADRL 33-36 ms"),
    "dvl, --workers 2": ("CADRL 0.78-0.90 s", "CADRL 33-36 ms"),
    "sarl": ("SARL 3.5 s", "SARL 43-69 ms"),
    "a2cmp": ("-", "-"),
    "a2cmp, act_batch 1": ("-", "-"),
}
WORKERS = {"dvl, --workers 2": 2}  # processes, where not 1
VARIANTS = {  # config overrides on top of the default config
    "dvl": [],
    "dvl, --workers 2": [],  # the ensemble's last member steps in a second process (docs/speed.md)
    "sarl": ["dvl.ensemble=1", "dvl.value_net=attention"],
    "a2cmp": ["a2cmp.imitation=false"],  # the 50 episodes before a sync acted side by side (docs/speed.md)
    "a2cmp, act_batch 1": ["a2cmp.imitation=false", "a2cmp.act_batch=1"],  # one by one, as Algorithm 3
}


class Timed:
    """Wraps a bound method and adds up the wall-clock time spent in it."""

    def __init__(self, fn) -> None:
        self.fn, self.total = fn, 0.0

    def __call__(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.total += time.perf_counter() - t0


def rl_episode(trainer, episodes: int, repeats: int) -> tuple[float, float]:
    """Best-of-repeats (acting, learning) seconds per RL episode of a trainer past its IL phase.

    A repeat runs at least ``episodes`` episodes, whole batches of them when the trainer
    acts several side by side.
    """
    learn = Timed(trainer.optimise)
    trainer.optimise = learn
    best_act = best_learn = np.inf
    for _ in range(repeats):
        learn.total, done = 0.0, 0
        t0 = time.perf_counter()
        while done < episodes:
            for _row in trainer.rl_episodes():
                trainer.sync()
                done += 1
        total = time.perf_counter() - t0
        best_act = min(best_act, (total - learn.total) / done)
        best_learn = min(best_learn, learn.total / done)
    return best_act, best_learn


def il_epoch(name: str, trainer, repeats: int, samples: int = IL_SAMPLES) -> float:
    """Best-of-repeats seconds of one imitation epoch over ``samples`` random samples (the values do not matter)."""
    from crowdplan.training.imitation import imitate_actor_critic, imitate_value

    rng = np.random.default_rng(0)
    best = np.inf
    if name.startswith("a2cmp"):
        ac = trainer.ac
        d = trainer.memory.data["state"].shape[1]
        data = {
            "state": rng.standard_normal((samples, d)).astype(np.float32),
            "action": rng.integers(0, trainer.actions.n, samples),
            "value": rng.standard_normal(samples).astype(np.float32),
            "regret": rng.random((samples, trainer.actions.n)).astype(np.float32),
        }
        for _ in range(repeats):
            t0 = time.perf_counter()
            imitate_actor_critic(
                trainer.learner, data, 1, ac.il_lr, ac.batch_size, ac.critic_coef, rng, ac.il_regret_coef
            )
            best = min(best, time.perf_counter() - t0)
        return best
    from crowdplan.policies.features import value_input_dim

    dc = trainer.dc
    d = value_input_dim(trainer.cfg.sim.n_humans)
    data = {
        "state": rng.standard_normal((samples, d)).astype(np.float32),
        "value": rng.standard_normal(samples).astype(np.float32),
    }
    for _ in range(repeats):
        t0 = time.perf_counter()
        imitate_value(trainer.model, data, 1, dc.il_lr, dc.momentum, dc.batch_size, rng)
        best = min(best, time.perf_counter() - t0)
    return best


def trainer_for(name: str, overrides: list[str], run_dir: str):
    from crowdplan.config import load_config
    from crowdplan.training.a2cmp import A2CMPTrainer
    from crowdplan.training.dvl import DVLTrainer

    cfg = load_config(overrides=[*VARIANTS[name], *overrides])
    if name.startswith("a2cmp"):
        tr = A2CMPTrainer(cfg, run_dir, progress=False)
        tr.stage = "rl"
    else:
        tr = DVLTrainer(cfg, run_dir, progress=False, workers=WORKERS.get(name, 1))
        tr.imitation()  # fills the replay memory, as the RL phase starts
        if WORKERS.get(name, 1) > 1:
            tr.optimise(1)  # starts the worker process (about 2 s) before anything is timed
    return tr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a smoke test: tiny counts, figures mean nothing")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--episodes", type=int, default=20, help="RL episodes per repeat")
    args = ap.parse_args()
    repeats, episodes = (1, 1) if args.quick else (args.repeats, args.episodes)

    from crowdplan.config import load_config
    from crowdplan.policies.registry import make_policy
    from crowdplan.training.common import setup_threads

    setup_threads(0)
    cfg = load_config()
    states = _states(cfg, 1 if args.quick else 10)
    if args.quick:
        states = states[:5]
    overrides = ["dvl.il_episodes=20" if args.quick else "dvl.il_episodes=100", "dvl.il_epochs=1"]
    overrides += ["dvl.validation_cases=0", "a2cmp.validation_cases=0"]
    if args.quick:
        overrides += ["dvl.batches_per_episode=2", "a2cmp.sync_every_episodes=2"]  # batches of 2 episodes
    il_samples = 200 if args.quick else IL_SAMPLES
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, name in enumerate(VARIANTS):
            tr = trainer_for(name, overrides, f"{tmp}/{i}")
            il = il_epoch(name, tr, repeats, il_samples)
            act, learn = rl_episode(tr, episodes, repeats)
            ms = latency(make_policy(name.split(",")[0], cfg), states, cfg.sim.time_step_s, repeats) * 1e3
            rows.append((name, il, act, learn, ms))
            tr.release()  # ends a worker process
    print(f"best of {repeats} repeats; RL: {episodes} early episodes per repeat; IL epoch: {il_samples} samples")
    print(
        "| algorithm | IL epoch (s) | RL episode: acting (s) | learning (s) | total (s) | CrowdNav RL episode "
        "| decision (ms) | CrowdNav decision |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, il, act, learn, ms in rows:
        ref_ep, ref_dec = CROWDNAV[name]
        print(f"| {name} | {il:.3f} | {act:.3f} | {learn:.3f} | {act + learn:.3f} | {ref_ep} | {ms:.3f} | {ref_dec} |")


if __name__ == "__main__":
    main()
