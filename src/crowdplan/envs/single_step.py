"""The single env's step on Python floats: :func:`~crowdplan.envs.crowd_env.advance` for one episode.

Through ``gym.make`` a step used to cost three times :class:`~crowdplan.sim.CrowdWorld`'s
own, nearly all of it numpy's per-call cost on arrays of one element (action lookup,
reward terms, outcomes, the observation). This does the same arithmetic on plain
numbers, so observations, rewards and infos are bit-identical to the batched code the
vector env runs (tests/envs/test_single_step.py replays long random episodes against it).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from crowdplan.config import Config
from crowdplan.envs.actions import ActionSet
from crowdplan.envs.observation import ROBOT_CENTRIC, action_frame, encode_one
from crowdplan.envs.rewards import goal_distance, one_step_terms, shaping_term, step_discount, total_reward
from crowdplan.sim import CrowdWorld
from crowdplan.sim.one_slot import step_one_slot
from crowdplan.types import Outcome


class SingleStep:
    """One step of a running one-slot world: ``(obs, reward, terminated, truncated, info)`` from an action index."""

    def __init__(self, world: CrowdWorld, actions: ActionSet, cfg: Config, observation: str, n_obstacles: int) -> None:
        self._world = world
        self._actions = actions
        # robot-centric headings turn with the goal direction each step, so they take the array path
        self._unit = None if actions.relative or observation == ROBOT_CENTRIC else actions.unit_velocities.tolist()
        self._cfg = cfg
        self._observation = observation
        self._n_obstacles = n_obstacles

    def observe(self) -> np.ndarray | dict[str, np.ndarray]:
        """The current observation."""
        return encode_one(self._world.state, self._observation, self._n_obstacles)

    def __call__(self, index: int) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step with a checked action index in ``[0, n)``."""
        world, cfg = self._world, self._cfg
        st, s, r = world.state, cfg.sim, cfg.reward
        if self._unit is not None:  # holonomic: unit velocity times v_pref, as ActionSet.to_velocity
            ux, uy = self._unit[index]
            v_pref = float(st.robot_v_pref[0])
            vx, vy = ux * v_pref, uy * v_pref
        else:
            frame = action_frame(self._observation, st.robot_full())
            vel = self._actions.env_velocity(np.array([index]), st.robot_v_pref, st.robot_theta, frame)
            ((vx, vy),) = vel.tolist()
        shaping = r.shaping != "none"
        if shaping:  # the potential's arithmetic on (1,) arrays, exactly as advance() does it
            before = goal_distance(st.robot_pos, st.robot_goal)
            discount = step_discount(r, s.time_step_s, st.robot_v_pref)
        e = step_one_slot(world, vx, vy)
        st = world.state
        shaping_value = 0.0
        if shaping:
            ended = np.array([e.collision or e.reached_goal])
            after = goal_distance(st.robot_pos, st.robot_goal)
            shaping_value = float(shaping_term(r, before, after, ended, discount, (1,))[0])
        terms = one_step_terms(
            r,
            e.min_separation_m,
            e.collision,
            e.reached_goal,
            e.timeout,
            s.discomfort_dist_m,
            s.time_step_s,
            shaping_value,
        )
        if e.collision:
            outcome = Outcome.COLLISION
        elif e.reached_goal:
            outcome = Outcome.SUCCESS
        elif e.timeout:
            outcome = Outcome.TIMEOUT
        else:
            outcome = Outcome.RUNNING
        info = {
            "outcome": outcome,
            "reward_terms": terms,
            "min_separation_m": e.min_separation_m,
            "time_s": float(st.time_s[0]),
        }
        obs = encode_one(st, self._observation, self._n_obstacles)
        return obs, float(total_reward(terms)), e.collision or e.reached_goal, e.timeout, info
