"""A Stable-Baselines3 ``VecEnv`` over the batched env, so SB3 trains at the batched world's speed.

``DummyVecEnv`` steps B single envs one after another; this adapter steps one
:class:`~crowdplan.envs.vector_env.CrowdNavVectorEnv` of B slots in a single
vectorised call and only translates the API. Sub-env i seeded with ``seed + i``
runs exactly the episodes of a ``DummyVecEnv`` of :class:`~crowdplan.envs.crowd_env.CrowdNavEnv`
seeded the same way (tested), so the two are interchangeable.

Needs Stable-Baselines3 (``pip install -e ".[sb3]"``)::

    from crowdplan.envs.sb3_vec_env import CrowdNavSB3VecEnv
    venv = CrowdNavSB3VecEnv(16, overrides=["sim.n_humans=5"])
    PPO("MlpPolicy", venv).learn(100_000)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from crowdplan.envs.rewards import TERMS
from crowdplan.envs.vector_env import CrowdNavVectorEnv
from crowdplan.errors import CrowdplanError
from crowdplan.types import Outcome

try:
    from stable_baselines3.common.vec_env import VecEnv
except ImportError as e:  # pragma: no cover - the extra is installed in CI
    raise CrowdplanError('the SB3 VecEnv adapter needs Stable-Baselines3: pip install -e ".[sb3]"') from e


class CrowdNavSB3VecEnv(VecEnv):
    """SB3's VecEnv API on :class:`CrowdNavVectorEnv` (same keyword arguments, autoreset fixed to SB3's).

    SB3's semantics: a finished sub-env is reset within the same ``step``; its ``obs``
    row is then the new episode's first observation, and its info holds
    ``terminal_observation`` (the last one), ``TimeLimit.truncated`` (a timeout, not a
    collision or the goal), ``is_success`` and the env's ``outcome``/``reward_terms``.
    ``env.set_options({"case": i})`` before ``reset()`` runs indexed case i, as in the single env.
    """

    def __init__(self, num_envs: int, **kwargs: Any) -> None:
        if "autoreset_mode" in kwargs:
            raise CrowdplanError("the SB3 adapter resets finished sub-envs itself; drop autoreset_mode")
        self.venv = CrowdNavVectorEnv(num_envs, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
        self.cfg = self.venv.cfg
        self.render_mode = self.venv.render_mode
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self.metadata = {**self.venv.metadata, **self.metadata}
        self._actions: np.ndarray | None = None

    def reset(self):
        options = [dict(o or {}) for o in self._options]
        cases = [o.pop("case", None) for o in options]
        unknown = sorted({k for o in options for k in o})
        if unknown:
            raise CrowdplanError(f"unknown reset option(s) {unknown}; the only option is 'case'")
        obs, info = self.venv.reset(seed=list(self._seeds), options={"cases": cases})
        self.reset_infos = self._infos(info)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs)

    def step_wait(self):
        if self._actions is None:
            raise CrowdplanError("call step_async(actions) before step_wait()")
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        self._actions = None
        done = terminated | truncated
        infos = self._infos(info)
        if done.any():
            final = self._infos(info["final_info"])
            for i in np.flatnonzero(done).tolist():
                self.reset_infos[i] = infos[i]
                last = infos[i] = final[i]
                last["terminal_observation"] = info["final_obs"][i]
                last["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                last["is_success"] = last["outcome"] == Outcome.SUCCESS
        return obs, reward.astype(np.float32), done, infos

    @staticmethod
    def _infos(info: dict[str, Any]) -> list[dict[str, Any]]:
        """Each sub-env's info in the single env's form (plain floats, an :class:`Outcome`)."""
        outcome = [Outcome(o) for o in info["outcome"].tolist()]
        terms = {k: info["reward_terms"][k].tolist() for k in TERMS}
        sep, time_s = info["min_separation_m"].tolist(), info["time_s"].tolist()
        return [
            {
                "outcome": outcome[i],
                "reward_terms": {k: v[i] for k, v in terms.items()},
                "min_separation_m": sep[i],
                "time_s": time_s[i],
            }
            for i in range(len(outcome))
        ]

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """One attribute of the shared batched env, repeated for each index (the sub-envs share it)."""
        return [getattr(self.venv, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise CrowdplanError(f"cannot set {attr_name!r} per sub-env: they share one batched world")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        raise CrowdplanError(f"cannot call {method_name!r} per sub-env: they share one batched world")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(list(self._get_indices(indices)))
