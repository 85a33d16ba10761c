"""Human behaviours: ORCA (RVO2) and constant velocity, over a batch of episodes."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from itertools import chain
from typing import Any

import numpy as np
import pyrvo

from crowdplan.config import OrcaConfig, SimConfig
from crowdplan.sim.geometry import preferred_velocity
from crowdplan.sim.orca import crowd_simulator
from crowdplan.sim.state import CrowdState

_to_tuple = pyrvo.Vector2.to_tuple


class OrcaHumans:
    """Humans driven by ORCA; the robot is an ORCA agent to them when visible.

    Humans react to the robot's observed state (position and current velocity)
    at the start of the step, as in CrowdNav. The simulators integrate the
    humans as :class:`~crowdplan.sim.world.CrowdWorld` does (in float32), so
    only velocities are read back each step.

    The step loop is the simulator's hot path: per slot it makes two RVO2 calls
    per human plus three, so it keeps bound methods per slot and drives them
    with ``map`` rather than Python loops.
    """

    def __init__(self, sim_cfg: SimConfig, orca_cfg: OrcaConfig, batch_size: int) -> None:
        self._sim_cfg = sim_cfg
        self._orca_cfg = orca_cfg
        self._n = sim_cfg.n_humans
        self._visible = sim_cfg.robot_visible
        self._sims: list[pyrvo.RVOSimulator | None] = [None] * batch_size
        self._calls: list[tuple[Callable[..., Any], ...]] = [()] * batch_size  # each slot's bound RVO2 methods
        self._robot_index = sim_cfg.n_humans  # the robot is added after the humans

    def reset(self, slot: int, state: CrowdState) -> None:
        sim = crowd_simulator(self._orca_cfg, self._sim_cfg.time_step_s, state, slot, self._visible)
        self._sims[slot] = sim
        self._calls[slot] = (
            sim.set_agent_position,
            sim.set_agent_velocity,
            sim.set_agent_pref_velocity,
            sim.do_step,
            sim.get_agent_velocity,
        )

    def step_slot(self, slot: int, robot_pos: list, robot_vel: list, pref: list) -> list[tuple[float, float]]:
        """One ORCA step of one slot: the humans' new velocities as ``(vx, vy)`` tuples.

        Args:
            slot: batch slot.
            robot_pos, robot_vel: the robot's ``[x, y]`` at the start of the step (ignored when invisible).
            pref: the humans' preferred velocities, one ``[x, y]`` per human.
        """
        set_pos, set_vel, set_pref, do_step, get_vel = self._calls[slot]
        if self._visible:
            set_pos(self._robot_index, robot_pos)
            set_vel(self._robot_index, robot_vel)
        agents = range(self._n)
        deque(map(set_pref, agents, pref), maxlen=0)
        do_step()
        return list(map(_to_tuple, map(get_vel, agents)))

    def velocities(self, state: CrowdState, active: np.ndarray, all_active: bool | None = None) -> np.ndarray:
        """New human velocities (B, N, 2) for the slots where ``active`` is true; others keep theirs.

        ``all_active`` (whether every slot is active) may be passed when the caller already knows it.
        """
        n = self._n
        if n == 0:
            return state.human_vel.copy()
        if all_active is None:
            all_active = bool(active.all())
        rows = range(len(self._sims)) if all_active else np.flatnonzero(active).tolist()
        pref = preferred_velocity(state.human_pos, state.human_goal, state.human_v_pref).tolist()
        robot_pos, robot_vel = state.robot_pos.tolist(), state.robot_vel.tolist()
        step_slot, values = self.step_slot, []
        for b in rows:
            values += step_slot(b, robot_pos[b], robot_vel[b], pref[b])
        new = np.fromiter(chain.from_iterable(values), np.float64, 2 * len(values)).reshape(-1, n, 2)
        if all_active:
            return new
        out = state.human_vel.copy()
        out[rows] = new
        return out


class ConstantVelocityHumans:
    """Humans that walk straight to their goals at v_pref and stop there (for tests)."""

    def __init__(self, sim_cfg: SimConfig, batch_size: int) -> None:
        self._dt = sim_cfg.time_step_s

    def reset(self, slot: int, state: CrowdState) -> None:
        pass

    def velocities(self, state: CrowdState, active: np.ndarray, all_active: bool | None = None) -> np.ndarray:
        delta = state.human_goal - state.human_pos
        dist = np.linalg.norm(delta, axis=-1)
        speed = np.minimum(state.human_v_pref, dist / self._dt)
        with np.errstate(divide="ignore", invalid="ignore"):
            vel = np.where(dist[..., None] > 1e-9, delta / np.maximum(dist, 1e-12)[..., None] * speed[..., None], 0.0)
        return np.where(active[:, None, None], vel, state.human_vel)


def make_humans(sim_cfg: SimConfig, orca_cfg: OrcaConfig, batch_size: int) -> OrcaHumans | ConstantVelocityHumans:
    if sim_cfg.human_policy == "orca":
        return OrcaHumans(sim_cfg, orca_cfg, batch_size)
    return ConstantVelocityHumans(sim_cfg, batch_size)
