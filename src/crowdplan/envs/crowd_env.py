"""The Gymnasium environment: one crowd-navigation episode on a one-slot :class:`~crowdplan.sim.CrowdWorld`.

The module-level helpers (config resolution, episode drawing, one batched step
with rewards and outcomes) are shared with :mod:`crowdplan.envs.vector_env`, so
the single env and every sub-env of the vector env run the very same code.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from crowdplan.config import Config, apply_overrides, config_from_dict, config_to_dict
from crowdplan.envs.actions import ActionSet
from crowdplan.envs.observation import (
    FLAT,
    ROBOT_CENTRIC,
    action_frame,
    check_observation_kind,
    n_observed_obstacles,
    observation_space,
)
from crowdplan.envs.rewards import TERMS, goal_distance, reward_terms, step_discount, total_reward
from crowdplan.envs.single_step import SingleStep
from crowdplan.errors import CrowdplanError
from crowdplan.scenarios import PHASES, case_rng, sample_episode
from crowdplan.sim import CrowdState, CrowdWorld, EpisodeSpec, StepEvents
from crowdplan.sim.world import ActionError
from crowdplan.types import Outcome

RENDER_MODES = ("human", "rgb_array")


def resolve_config(config: Config | None, overrides: Sequence[str] = (), scenario: str | None = None) -> Config:
    """``config`` (or the defaults) with ``scenario`` set, then the ``section.key=value`` overrides applied."""
    cfg = config or Config()
    if scenario is not None:
        cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, scenario=scenario))
    if isinstance(overrides, str):
        overrides = [overrides]
    if overrides:
        cfg = config_from_dict(apply_overrides(config_to_dict(cfg), list(overrides)))
    return cfg


def check_phase(phase: str) -> str:
    if phase not in PHASES:
        raise CrowdplanError(f"unknown phase {phase!r}; use one of {', '.join(PHASES)}")
    return phase


def check_case(case: Any) -> int:
    if isinstance(case, bool) or not isinstance(case, (int, np.integer)) or case < 0:
        raise CrowdplanError(f"case {case!r} is not a valid case index; pass a non-negative integer")
    return int(case)


def draw_episode(np_random: np.random.Generator, cfg: Config, phase: str, case: int | None = None) -> EpisodeSpec:
    """The next episode: indexed case ``case`` of the phase, or a fresh one from ``np_random``.

    A fresh episode takes exactly one draw from ``np_random`` (the seed of its own
    generator), so the env's stream advances the same amount whatever the
    scenario's rejection sampling needed.
    """
    rng = case_rng(phase, case) if case is not None else np.random.default_rng(int(np_random.integers(2**63 - 1)))
    return sample_episode(rng, cfg.sim, phase, cfg.world)


def check_actions(actions: Any, action_set: ActionSet, batch_size: int) -> np.ndarray:
    """Action indices as an int64 array of shape (B,), or an :class:`ActionError` naming the problem."""
    n = action_set.n
    if batch_size == 1 and type(actions) in (int, np.int64) and 0 <= actions < n:
        return np.array([actions], dtype=np.int64)  # the common case, without array checks
    a = np.asarray(actions)
    if a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
        raise ActionError(f"action {actions!r} is not an integer index; pass integers in [0, {n - 1}]")
    if a.size != batch_size or a.ndim > 1:
        raise ActionError(f"expected {batch_size} action index(es), got an array of shape {a.shape}")
    a = a.reshape(batch_size).astype(np.int64)
    if np.any((a < 0) | (a >= n)):
        bad = a[(a < 0) | (a >= n)][0]
        raise ActionError(f"action index {bad} is outside the action set [0, {n - 1}]")
    return a


def outcomes(events: StepEvents) -> np.ndarray:
    """Outcome values (B,) of one step's events (``Outcome.RUNNING`` where the episode goes on)."""
    out = np.where(events.timeout, Outcome.TIMEOUT.value, Outcome.RUNNING.value)
    out = np.where(events.reached_goal, Outcome.SUCCESS.value, out)
    return np.where(events.collision, Outcome.COLLISION.value, out).astype(np.int64)


def separation_now(state: CrowdState) -> np.ndarray:
    """Smallest robot-human surface gap (B,) of the current positions (inf without humans)."""
    if state.human_pos.shape[1] == 0:
        return np.full(state.robot_pos.shape[0], np.inf)
    centre = np.linalg.norm(state.human_pos - state.robot_pos[:, None, :], axis=-1)
    gaps = centre - state.human_radius - state.robot_radius[:, None]
    return np.where(state.human_radius >= 0, gaps, np.inf).min(axis=1)  # absent pedestrians are no one


def advance(world: CrowdWorld, action_set: ActionSet, cfg: Config, indices: np.ndarray, kind: str = FLAT):
    """Step every running slot with the given action indices (B,); finished slots are left as they are.

    ``kind`` is the observation kind, whose frame the action headings are read in (:func:`action_frame`).

    Returns:
        (events, reward terms {name: (B,)}, rewards (B,), outcome values (B,)).
    """
    st = world.state
    frame = action_frame(kind, st.robot_full()) if kind == ROBOT_CENTRIC else 0.0
    vel = action_set.env_velocity(indices, st.robot_v_pref, st.robot_theta, frame)
    s = cfg.sim
    before = goal_distance(st.robot_pos, st.robot_goal)
    discount = step_discount(cfg.reward, s.time_step_s, st.robot_v_pref)
    events = world.step(vel)
    after = world.state
    terms = reward_terms(
        cfg.reward,
        events.min_separation_m,
        events.collision,
        events.reached_goal,
        events.timeout,
        s.discomfort_dist_m,
        s.time_step_s,
        goal_dist_m=before,
        next_goal_dist_m=goal_distance(after.robot_pos, after.robot_goal),
        discount=discount,
    )
    return events, terms, total_reward(terms), outcomes(events)


class CrowdNavEnv(gym.Env):
    """Robot navigation through a crowd of ORCA humans: the A2CMP paper's setting (Zhou, Huang and Fränti).

    ## Description
    A holonomic disc robot must reach its goal through N humans (5 by default) that
    move by ORCA and, by default, see and avoid the robot. Scenario
    ``circle_crossing`` puts humans on a 4 m circle heading for the antipodal
    point; ``square_crossing`` has them cross a 10 m square. Paper §II and §IV.

    ## Observation Space
    ``observation="flat"`` (default): ``Box(9 + 5N,)`` float32, the joint state, world frame.

    | Index       | Observation                          | Unit  |
    |-------------|--------------------------------------|-------|
    | 0, 1        | robot position px, py                | m     |
    | 2, 3        | robot velocity vx, vy                | m/s   |
    | 4           | robot radius                         | m     |
    | 5, 6        | robot goal gx, gy                    | m     |
    | 7           | robot preferred speed v_pref         | m/s   |
    | 8           | robot heading theta, in [-pi, pi]    | rad   |
    | 9+5i .. +1  | human i position px, py              | m     |
    | 11+5i .. +1 | human i velocity vx, vy              | m/s   |
    | 13+5i       | human i radius                       | m     |

    ``observation="structured"``: ``Dict(robot=Box(9,), humans=Box(N, 5), mask=Box(N,))``,
    the same numbers with a 1/0 mask of real humans (all ones for a fixed crowd). In a scene
    with static obstacles (config ``[world]``, docs/world.md) it also holds
    ``obstacles=Box(K, 5)`` and ``obstacle_mask=Box(K,)``: the robot's K nearest obstacle
    edges as their nearest points in the human layout, at rest and of zero radius.
    ``observation="robot_centric"``: ``Box(7 + 6N,)`` in the goal frame, with the action
    headings read in that frame too (:mod:`crowdplan.envs.observation`).

    ## Action Space
    ``Discrete(81)``: 0 is stop; ``1 + 5h + s`` moves at heading ``h * 22.5`` degrees and
    speed ``(s + 1) / 5 * v_pref`` (16 headings x 5 speeds + stop, §IV.A), through
    :class:`~crowdplan.envs.actions.ActionSet`, the single index-to-velocity mapping.
    An index outside the set, a float or a NaN raises :class:`~crowdplan.sim.world.ActionError`.

    ## Rewards
    Paper Eq. 20 from :mod:`crowdplan.envs.rewards`: -0.25 on collision, +1 on reaching
    the goal, a discomfort penalty when the robot passes closer than d < 0.2 m to a human
    (``(d - 0.2) * 0.5 * dt`` by default, CrowdNav's; ``reward.discomfort_form``), 0 otherwise.
    ``reward.shaping = "progress"`` adds the potential-based progress term ``shaping`` (0 by
    default). ``info["reward_terms"]`` holds each term.

    ## Starting State
    ``phase="train"``: the robot starts at a random point of the circle with its goal
    opposite (``sim.train_positions = "disc"``: its goal anywhere in the disc, the start
    opposite); ``"val"``/``"test"``: it goes from (-4, 0) to (4, 0). Humans are placed
    without overlap. ``reset(options={"case": i})`` runs indexed case i of the phase,
    the same crowd that ``crowdplan evaluate`` uses for case i.

    ## Episode End
    ``terminated``: the robot collides with a human or an obstacle (at any time within the
    step) or reaches its goal. ``truncated``: the time limit (25 s = 100 steps) passes first.

    ## Info
    ``outcome`` (:class:`~crowdplan.types.Outcome`), ``reward_terms`` ({name: float}),
    ``min_separation_m`` (smallest gap to any human over the step) and ``time_s``.

    ## Arguments
    ```python
    import crowdplan.envs, gymnasium
    env = gymnasium.make("crowdplan/CircleCrossing-v0", phase="test", overrides=["sim.n_humans=10"])
    ```
    - ``config``: a :class:`~crowdplan.config.Config` (defaults: crowdplan's; ``load_config("paper")``
      gives the paper as written).
    - ``render_mode``: ``None``, ``"human"`` or ``"rgb_array"``.
    - ``phase``: ``"train"``, ``"val"`` or ``"test"``.
    - ``overrides``: ``"section.key=value"`` strings applied on top of ``config``.
    - ``observation``: ``"flat"``, ``"structured"`` or ``"robot_centric"``.
    - ``scenario``: overrides ``config.sim.scenario`` (the registered ids set it).

    ## Version History
    - v0: initial version.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 4}

    def __init__(
        self,
        config: Config | None = None,
        render_mode: str | None = None,
        phase: str = "train",
        overrides: Sequence[str] = (),
        observation: str = FLAT,
        scenario: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise CrowdplanError(f"unknown render_mode {render_mode!r}; use one of {', '.join(RENDER_MODES)} or None")
        self.cfg = resolve_config(config, overrides, scenario)
        self.phase = check_phase(phase)
        self.observation = check_observation_kind(observation)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.cfg.sim.time_step_s))}
        self.actions = ActionSet(self.cfg.actions, self.cfg.sim)
        self.action_space = spaces.Discrete(self.actions.n)
        self.observation_space = observation_space(self.observation, self.cfg.sim, self.cfg.world)
        self._n_obstacles = n_observed_obstacles(self.cfg.world)
        self._world = CrowdWorld(self.cfg.sim, self.cfg.orca, 1, self.cfg.world)
        self._step = SingleStep(self._world, self.actions, self.cfg, self.observation, self._n_obstacles)
        self._running = False
        self._renderer = None
        self.case: int | None = None  # the indexed case being run, if any

    @property
    def state(self) -> CrowdState:
        """The simulator state (batch of one); read it, don't write it."""
        return self._world.state

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        case = options.pop("case", None)
        if options:
            raise CrowdplanError(f"unknown reset option(s) {sorted(options)}; the only option is 'case'")
        self.case = None if case is None else check_case(case)
        self._world.reset(0, draw_episode(self.np_random, self.cfg, self.phase, self.case))
        self._running = True
        info = {
            "outcome": Outcome.RUNNING,
            "reward_terms": {k: 0.0 for k in TERMS},
            "min_separation_m": float(separation_now(self._world.state)[0]),
            "time_s": 0.0,
        }
        if self.render_mode == "human":
            self.render()
        return self._step.observe(), info

    def step(self, action):
        if not self._running:
            raise CrowdplanError("the episode has ended (or never started); call reset() before step()")
        if type(action) in (int, np.int64) and 0 <= action < self.actions.n:
            index = int(action)  # the common case, without array checks
        else:
            index = int(check_actions(action, self.actions, 1)[0])
        # advance() on Python floats: the same numbers without numpy's per-call cost (envs/single_step.py).
        obs, reward, terminated, truncated, info = self._step(index)
        self._running = not (terminated or truncated)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human' to make()")
            return None
        if self._renderer is None:
            from crowdplan.envs.rendering import CrowdRenderer

            self._renderer = CrowdRenderer(self.cfg.sim, self.render_mode, self.metadata["render_fps"])
        return self._renderer.draw(self._world.state, 0)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
