"""A Stable-Baselines3 model trained on crowdplan's Gymnasium env, as a crowdplan policy.

The model sees what the env would have given it (:func:`~crowdplan.envs.observation.encode_arrays`)
and its action index becomes a velocity the way the env maps it
(:meth:`~crowdplan.envs.actions.ActionSet.env_velocity`), so ``crowdplan evaluate``
scores it on the same cases as every other policy.

Loading an SB3 zip unpickles (cloudpickle) objects stored in it, which can run
arbitrary code: only load files you trust. crowdplan's own checkpoints never unpickle.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from crowdplan import types as T
from crowdplan.config import Config
from crowdplan.envs.actions import ActionSet
from crowdplan.envs.observation import action_frame, encode_arrays, kind_of_space, observation_space
from crowdplan.errors import CrowdplanError
from crowdplan.policies.base import Observation, PolicyOutput


class SB3Policy:
    """Acts with an SB3 model's ``predict`` (greedy) or samples its action distribution with ``rng``."""

    def __init__(self, model: Any, cfg: Config, kind: str, mode: str = "greedy", name: str = "sb3") -> None:
        if mode not in ("greedy", "sample"):
            raise CrowdplanError(f"unknown mode {mode!r}; use greedy or sample")
        if mode == "sample" and not hasattr(model.policy, "get_distribution"):
            raise CrowdplanError(f"a {type(model).__name__} model has no action distribution to sample; drop --sample")
        self.model, self.kind, self.mode, self.name = model, kind, mode, name
        self.actions = ActionSet(cfg.actions, cfg.sim)

    def act(self, obs: Observation, rng: np.random.Generator) -> PolicyOutput:
        x = encode_arrays(obs.robot, obs.humans, self.kind)
        if self.mode == "greedy":
            index, _ = self.model.predict(x, deterministic=True)
        else:  # sample with the rollout's generator, not torch's global one
            import torch

            with torch.no_grad():
                tensor, _ = self.model.policy.obs_to_tensor(x)
                probs = self.model.policy.get_distribution(tensor).distribution.probs.cpu().numpy()
            u = rng.random((probs.shape[0], 1))
            index = np.minimum((probs.cumsum(axis=1) < u).sum(axis=1), probs.shape[1] - 1)
        index = np.asarray(index, dtype=np.int64).reshape(obs.batch_size)
        r = obs.robot
        vel = self.actions.env_velocity(index, r[:, T.R_VPREF], r[:, T.R_THETA], action_frame(self.kind, r))
        return PolicyOutput(velocities=vel, action_index=index)


def load_sb3_policy(path: str, cfg: Config, mode: str = "greedy") -> SB3Policy:
    """The SB3 model in ``path`` (PPO, A2C or DQN), checked against the scene's observation and action spaces."""
    file = Path(path).expanduser()
    if not file.is_file():
        raise CrowdplanError(f"no SB3 model file {path!r}; give the .zip that model.save() wrote")
    algo = _algorithm(file)
    try:
        model = algo.load(file, device="cpu")
    except Exception as e:
        raise CrowdplanError(
            f"{path!r} is not a loadable {algo.__name__} model ({type(e).__name__}); "
            "give the .zip that model.save() wrote"
        ) from e
    kind = kind_of_space(model.observation_space)
    expected = observation_space(kind, cfg.sim)
    if _shapes(model.observation_space) != _shapes(expected):
        raise CrowdplanError(
            f"{path!r} was trained on {kind} observations of shape {_shapes(model.observation_space)} but this scene "
            f"gives {_shapes(expected)} ({cfg.sim.n_humans} humans); evaluate with the crowd size it was trained on"
        )
    n = ActionSet(cfg.actions, cfg.sim).n
    if not isinstance(model.action_space, spaces.Discrete) or int(model.action_space.n) != n:
        raise CrowdplanError(
            f"{path!r} was trained on action space {model.action_space} but crowdplan's action set here is "
            f"Discrete({n}); train it on crowdplan's env with the same [actions] settings"
        )
    return SB3Policy(model, cfg, kind, mode, name=f"sb3:{file.stem}")


def _shapes(space: spaces.Space) -> Any:
    if isinstance(space, spaces.Dict):
        return {k: _shapes(v) for k, v in space.spaces.items()}
    return tuple(space.shape) if space.shape is not None else str(space)


def _algorithm(file: Path):
    """The SB3 class that saved ``file``: DQN for a DQN policy, else PPO (A2C's zips load the same way)."""
    try:
        from stable_baselines3 import DQN, PPO
    except ImportError:
        raise CrowdplanError('--policy sb3:... needs Stable-Baselines3: pip install -e ".[sb3]"') from None
    try:
        with zipfile.ZipFile(file) as z:
            data = json.loads(z.read("data"))
    except (zipfile.BadZipFile, KeyError, ValueError, OSError) as e:
        raise CrowdplanError(
            f"{str(file)!r} is not an SB3 model zip ({type(e).__name__}); give the .zip that model.save() wrote"
        ) from e
    module = str(data.get("policy_class", {}).get("__module__", "")) if isinstance(data, dict) else ""
    return DQN if ".dqn." in module else PPO
