"""Train Stable-Baselines3's PPO on a crowdplan env, unchanged, then score it on the indexed test cases.

    pip install "stable-baselines3==2.9.2"     # or: pip install -e ".[sb3]"
    python examples/train_ppo_sb3.py                       # a tiny smoke-sized run (2048 steps)
    python examples/train_ppo_sb3.py --timesteps 2000000 --n-envs 16 --out runs/ppo.zip
    crowdplan evaluate --policy sb3:runs/ppo.zip                # score the saved model like any policy

PPO from scratch on the paper's sparse reward and world-frame observation learns to stand
still; the paper's methods start from demonstrations instead (``crowdplan train``). What makes
PPO reach the goal is the robot-centred observation (actions in the goal frame), progress
shaping and a collision penalty above the shaping a collision collects. Measured with the
command below (one seed, 2M steps, 14 min): 0.954 success on the 500 test cases; the curve and
the trials are in docs/learning-from-scratch.md:

    python examples/train_ppo_sb3.py --timesteps 2000000 --n-envs 16 --observation robot_centric \
        --batch-size 256 --n-steps 512 --set reward.shaping=progress --set reward.collision=-1 \
        --log-dir runs/ppo --eval-every 100000 --out runs/ppo/model.zip   # curve.jsonl, progress.csv, summary.json
    python examples/train_ppo_sb3.py --init runs/ppo/model.zip --timesteps 1000000 ...  # go on, same flags

The discount is the paper's, gamma ** (dt * v_pref) per step, so returns are comparable
with crowdplan's (and the shaping's discount matches PPO's). See docs/learning-from-scratch.md.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import crowdplan.envs  # noqa: F401  (registers the ids)
from crowdplan.envs.observation import OBSERVATIONS
from crowdplan.envs.rewards import step_discount
from crowdplan.types import Outcome


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--env-id", default="crowdplan/CircleCrossing-v0", choices=sorted(crowdplan.envs.ENV_IDS))
    p.add_argument("--timesteps", type=int, default=2048, help="training budget in env steps (default: tiny)")
    p.add_argument("--n-envs", type=int, default=1, help="parallel envs")
    p.add_argument(
        "--vec",
        default="crowdplan",
        choices=("crowdplan", "dummy"),
        help="crowdplan: one batched world (CrowdNavSB3VecEnv); dummy: SB3's DummyVecEnv of single envs",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE")
    p.add_argument("--observation", default="flat", choices=OBSERVATIONS, help="robot_centric: the goal frame")
    p.add_argument("--batch-size", type=int, default=64, help="PPO minibatch size")
    p.add_argument("--n-steps", type=int, default=2048, help="PPO rollout length per env (capped by the budget)")
    p.add_argument("--n-epochs", type=int, default=10, help="PPO epochs per rollout")
    p.add_argument("--ent-coef", type=float, default=0.0, help="PPO entropy bonus")
    p.add_argument("--learning-rate", type=float, default=3e-4, help="PPO step size")
    p.add_argument("--eval-episodes", type=int, default=20, help="indexed test cases scored after training")
    p.add_argument("--out", default=None, help="save the trained model here (.zip)")
    p.add_argument(
        "--init",
        default=None,
        help="continue training this saved PPO zip (same env settings); --timesteps counts its steps too",
    )
    p.add_argument("--device", default="cpu")
    p.add_argument("--log-dir", default=None, help="write SB3 monitor CSVs, curve.jsonl and summary.json here")
    p.add_argument("--eval-every", type=int, default=100_000, help="with --log-dir: env steps between curve points")
    p.add_argument("--curve-episodes", type=int, default=100, help="with --log-dir: test cases per curve point")
    return p.parse_args(argv)


def main(argv=None) -> dict:
    """Train, evaluate on test cases 0..N-1 and return the model and the outcome rates."""
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
    except ImportError:
        raise SystemExit('this example needs Stable-Baselines3: pip install "stable-baselines3==2.9.2"') from None
    args = parse_args(argv)
    if args.init and not Path(args.init).is_file():
        raise SystemExit(f"--init {args.init!r}: no such model zip; give the .zip that --out wrote")
    import torch

    torch.set_num_threads(1)  # a 64-unit MLP: extra BLAS threads only contend
    log_dir = Path(args.log_dir) if args.log_dir else None
    if log_dir is not None:
        log_dir.mkdir(parents=True, exist_ok=True)
    env_kwargs = {"overrides": args.overrides, "observation": args.observation, "phase": "train"}
    monitor = log_dir / "monitor" if log_dir is not None else None  # SB3 monitor CSVs: one row per episode
    if monitor is not None:
        monitor.mkdir(exist_ok=True)
    if args.vec == "crowdplan":  # the batched world: same episodes as DummyVecEnv, several times the steps/s
        from stable_baselines3.common.vec_env import VecMonitor

        from crowdplan.envs.sb3_vec_env import CrowdNavSB3VecEnv

        scenario = crowdplan.envs.ENV_IDS[args.env_id]
        filename = str(monitor / "vec") if monitor is not None else None
        venv = VecMonitor(CrowdNavSB3VecEnv(args.n_envs, scenario=scenario, **env_kwargs), filename=filename)
        venv.seed(args.seed)
        cfg = venv.unwrapped.cfg
    else:
        dirname = str(monitor) if monitor is not None else None
        venv = make_vec_env(args.env_id, n_envs=args.n_envs, seed=args.seed, env_kwargs=env_kwargs, monitor_dir=dirname)
        cfg = venv.envs[0].unwrapped.cfg
    gamma = float(step_discount(cfg.reward, cfg.sim.time_step_s, cfg.sim.robot_v_pref))
    n_steps = max(64, min(args.n_steps, args.timesteps // args.n_envs))  # one rollout at least, even for a tiny budget
    hyper = {"n_steps": n_steps, "batch_size": args.batch_size, "n_epochs": args.n_epochs, "gamma": gamma}
    hyper.update(ent_coef=args.ent_coef, learning_rate=args.learning_rate, seed=args.seed, device=args.device)
    if args.init:  # a run cut short goes on: its step count carries over
        model = PPO.load(args.init, env=venv, **hyper)
    else:
        model = PPO("MultiInputPolicy" if args.observation == "structured" else "MlpPolicy", venv, verbose=0, **hyper)
    callback = None
    if log_dir is not None:
        from stable_baselines3.common.logger import configure

        model.set_logger(configure(str(log_dir), ["csv"]))  # progress.csv: entropy, value loss, ... per rollout
        callback = _curve_callback(args, log_dir / "curve.jsonl")
    model.learn(
        total_timesteps=max(0, args.timesteps - model.num_timesteps), callback=callback, reset_num_timesteps=False
    )
    if args.out:
        model.save(args.out)
    rates = score(model, args, args.eval_episodes)
    summary = ", ".join(f"{k} {v:.2f}" for k, v in rates.items())
    print(f"PPO after {model.num_timesteps} steps on {args.eval_episodes} test cases: {summary}")
    if log_dir is not None:
        row = {"timesteps": model.num_timesteps, "episodes": args.eval_episodes, "overrides": args.overrides, **rates}
        (log_dir / "summary.json").write_text(json.dumps(row, indent=1) + "\n")
    return {"model": model, **rates}


def score(model, args: argparse.Namespace, episodes: int) -> dict[str, float]:
    """Greedy outcome rates on test cases 0..episodes-1: the same crowds `crowdplan evaluate` uses."""
    env = gym.make(args.env_id, phase="test", overrides=args.overrides, observation=args.observation)
    outcomes = []
    for case in range(episodes):
        obs, info = env.reset(options={"case": case})
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(int(action))
            done = terminated or truncated
        outcomes.append(info["outcome"])
    env.close()
    ended = (Outcome.SUCCESS, Outcome.COLLISION, Outcome.TIMEOUT)
    return {f"{o.name.lower()}_rate": float(np.mean([x == o for x in outcomes])) for o in ended}


def _curve_callback(args: argparse.Namespace, path: Path):
    """Appends a test-case score to ``path`` every ``--eval-every`` env steps (the learning curve)."""
    from stable_baselines3.common.callbacks import BaseCallback

    path.write_text("")

    class Curve(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_at = args.eval_every
            self.start = time.perf_counter()

        def _on_training_start(self) -> None:
            self.next_at = (self.model.num_timesteps // args.eval_every + 1) * args.eval_every  # after --init too

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_at:
                self.next_at += args.eval_every
                row = {
                    "timesteps": self.num_timesteps,
                    "wall_s": round(time.perf_counter() - self.start, 1),
                    **score(self.model, args, args.curve_episodes),
                }
                with path.open("a") as f:
                    f.write(json.dumps(row) + "\n")
                self.model.save(path.with_name("latest.zip"))  # a long run cut short keeps its last point
            return True

    return Curve()


if __name__ == "__main__":
    main()
