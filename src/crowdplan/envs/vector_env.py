"""B crowd-navigation episodes stepped at once on one batched :class:`~crowdplan.sim.CrowdWorld`.

Unlike a ``SyncVectorEnv`` of B single envs, one world steps every episode in a
single vectorised call; the per-episode code (episode draws, actions, rewards,
outcomes) is the single env's, so sub-env i seeded with ``seed + i`` runs exactly
the episodes of a :class:`~crowdplan.envs.crowd_env.CrowdNavEnv` reset with that seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from crowdplan.config import Config
from crowdplan.envs.actions import ActionSet
from crowdplan.envs.crowd_env import (
    advance,
    check_actions,
    check_case,
    check_phase,
    draw_episode,
    resolve_config,
    separation_now,
)
from crowdplan.envs.observation import (
    FLAT,
    check_observation_kind,
    encode,
    n_observed_obstacles,
    observation_space,
    select,
)
from crowdplan.envs.rewards import TERMS
from crowdplan.errors import CrowdplanError
from crowdplan.sim import CrowdWorld
from crowdplan.types import Outcome


class CrowdNavVectorEnv(VectorEnv):
    """The vector form of :class:`~crowdplan.envs.crowd_env.CrowdNavEnv` (same arguments, plus ``num_envs``).

    Follows Gymnasium 1.x semantics: batched observations, rewards (B,) and flags (B,);
    infos as a dict of arrays, each key ``k`` paired with a boolean mask ``"_k"`` of the
    sub-envs that report it; ``info["outcome"]`` holds :class:`~crowdplan.types.Outcome`
    values as int64. ``autoreset_mode`` is ``NEXT_STEP`` by default: the step after a
    sub-env terminates or truncates resets it, ignores its action and returns its first
    observation with reward 0. ``SAME_STEP`` resets at once and puts the last observation
    and info under ``"final_obs"``/``"final_info"``; ``DISABLED`` leaves resets to
    ``reset(options={"reset_mask": mask})``.

    Reset options: ``"reset_mask"`` (bool array (B,)) resets only those sub-envs;
    ``"cases"`` (B case indices, ``None`` for a fresh draw) runs indexed cases.
    """

    def __init__(
        self,
        num_envs: int,
        config: Config | None = None,
        render_mode: str | None = None,
        phase: str = "train",
        overrides: Sequence[str] = (),
        observation: str = FLAT,
        scenario: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
    ) -> None:
        if num_envs < 1:
            raise CrowdplanError(f"num_envs must be at least 1, got {num_envs}")
        if render_mode not in (None, "rgb_array"):
            raise CrowdplanError(f"unknown render_mode {render_mode!r} for the vector env; use 'rgb_array' or None")
        self.cfg = resolve_config(config, overrides, scenario)
        self.phase = check_phase(phase)
        self.observation = check_observation_kind(observation)
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.num_envs = num_envs
        self.render_mode = render_mode
        fps = max(1, round(1.0 / self.cfg.sim.time_step_s))
        self.metadata = {"autoreset_mode": self.autoreset_mode, "render_modes": ["rgb_array"], "render_fps": fps}
        self.actions = ActionSet(self.cfg.actions, self.cfg.sim)
        self.single_action_space = spaces.Discrete(self.actions.n)
        self.single_observation_space = observation_space(self.observation, self.cfg.sim, self.cfg.world)
        self._n_obstacles = n_observed_obstacles(self.cfg.world)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._world = CrowdWorld(self.cfg.sim, self.cfg.orca, num_envs, self.cfg.world)
        self._rngs: list[np.random.Generator | None] = [None] * num_envs  # one stream per sub-env, as in a single env
        self._started = False
        self._renderer = None
        self.cases: list[int | None] = [None] * num_envs

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        b = self.num_envs
        if seed is None or isinstance(seed, (int, np.integer)):
            super().reset(seed=None if seed is None else int(seed))
            seeds = [None if seed is None else int(seed) + i for i in range(b)]
        else:
            seeds = [None if s is None else int(s) for s in seed]
            if len(seeds) != b:
                raise CrowdplanError(f"got {len(seeds)} seeds for {b} sub-envs; pass one int or a list of {b}")
        options = dict(options or {})
        mask = np.asarray(options.pop("reset_mask", np.ones(b, dtype=bool)))
        cases = options.pop("cases", [None] * b)
        if options:
            raise CrowdplanError(f"unknown reset option(s) {sorted(options)}; the options are 'reset_mask' and 'cases'")
        if mask.dtype != np.bool_ or mask.shape != (b,) or not mask.any():
            raise CrowdplanError(f"reset_mask must be a bool array of shape ({b},) with at least one True")
        if not self._started and not mask.all():
            raise CrowdplanError("the first reset() must reset every sub-env; drop reset_mask")
        if len(cases) != b:
            raise CrowdplanError(f"got {len(cases)} cases for {b} sub-envs; pass one per sub-env (None: a fresh draw)")
        for i in np.flatnonzero(mask).tolist():
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
        self._reset_slots(mask, cases)
        self._started = True
        return encode(self._world.state, self.observation, self._n_obstacles), self._reset_info(mask)

    def _reset_slots(self, mask: np.ndarray, cases: Sequence[int | None]) -> None:
        for i in np.flatnonzero(mask).tolist():
            case = None if cases[i] is None else check_case(cases[i])
            rng = self._rngs[i]
            assert rng is not None, "reset() seeds a sub-env before its first episode"
            self._world.reset(i, draw_episode(rng, self.cfg, self.phase, case))
            self.cases[i] = case

    def _reset_info(self, mask: np.ndarray) -> dict[str, Any]:
        zero = np.zeros(self.num_envs)
        running = np.full(self.num_envs, Outcome.RUNNING.value, dtype=np.int64)
        sep = np.where(mask, separation_now(self._world.state), 0.0)
        return _infos(mask, running, {k: zero for k in TERMS}, sep, zero)

    def step(self, actions):
        if not self._started:
            raise CrowdplanError("call reset() before step()")
        world, b = self._world, self.num_envs
        ended = world.done.copy()  # ended last step: next-step autoreset pending
        if self.autoreset_mode == AutoresetMode.DISABLED and ended.any():
            i = int(np.flatnonzero(ended)[0])
            raise CrowdplanError(f"sub-env {i} has ended; reset it with reset(options={{'reset_mask': mask}}) first")
        index = check_actions(actions, self.actions, b)
        # ended slots stay put
        events, terms, reward, outcome = advance(world, self.actions, self.cfg, index, self.observation)
        terminated = events.collision | events.reached_goal
        truncated = events.timeout.copy()
        reward = np.where(ended, 0.0, reward)
        stepped = ~ended
        infos = _infos(stepped, outcome, terms, np.where(stepped, events.min_separation_m, 0.0), world.state.time_s)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and ended.any():
            self._reset_slots(ended, [None] * b)
            _merge(infos, self._reset_info(ended), ended)
        obs = encode(world.state, self.observation, self._n_obstacles)
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            final_obs = np.full(b, None, dtype=object)
            for i in np.flatnonzero(done).tolist():
                final_obs[i] = select(obs, i)
            final_info = _infos(done, outcome, terms, events.min_separation_m, world.state.time_s)
            self._reset_slots(done, [None] * b)
            obs = encode(world.state, self.observation, self._n_obstacles)
            _merge(infos, self._reset_info(done), done)
            infos.update(final_obs=final_obs, _final_obs=done.copy(), final_info=final_info, _final_info=done.copy())
        return obs, reward, terminated, truncated, infos

    def render(self):
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from crowdplan.envs.rendering import CrowdRenderer

            self._renderer = CrowdRenderer(self.cfg.sim, "rgb_array", self.metadata["render_fps"])
        return tuple(self._renderer.draw(self._world.state, i) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _infos(mask, outcome, terms, min_sep, time_s) -> dict[str, Any]:
    """A dict-of-arrays info with ``"_key"`` masks; entries outside ``mask`` are zero, as Gymnasium leaves them."""
    m = np.asarray(mask, dtype=bool)

    def masked(x, dtype=np.float64):
        return np.where(m, np.asarray(x, dtype=dtype), 0).astype(dtype)

    terms_info: dict[str, Any] = {}
    for k in TERMS:
        terms_info[k], terms_info[f"_{k}"] = masked(terms[k]), m.copy()
    info = {
        "outcome": masked(outcome, np.int64),
        "reward_terms": terms_info,
        "min_separation_m": masked(min_sep),
        "time_s": masked(time_s),
    }
    for k in list(info):
        info[f"_{k}"] = m.copy()
    return info


def _merge(into: dict[str, Any], new: dict[str, Any], mask: np.ndarray) -> None:
    """Overwrite the entries of ``into`` selected by ``mask`` with those of ``new`` (same keys), masks included."""
    for k, v in new.items():
        if isinstance(v, dict):
            _merge(into[k], v, mask)
        elif k.startswith("_"):
            into[k] = into[k] | v
        else:
            into[k] = np.where(mask, v, into[k])
