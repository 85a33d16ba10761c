"""Human behaviours: ORCA (RVO2) and constant velocity, over a batch of episodes."""

from __future__ import annotations

import numpy as np

from crowdplan.config import OrcaConfig, SimConfig
from crowdplan.sim.geometry import preferred_velocity
from crowdplan.sim.orca import add_agents, new_simulator
from crowdplan.sim.state import CrowdState


class OrcaHumans:
    """Humans driven by ORCA; the robot is an ORCA agent to them when visible.

    Humans react to the robot's observed state (position and current velocity)
    at the start of the step, as in CrowdNav. The simulators integrate the
    humans exactly as :class:`~crowdplan.sim.world.CrowdWorld` does, so only
    velocities are read back each step.
    """

    def __init__(self, sim_cfg: SimConfig, orca_cfg: OrcaConfig, batch_size: int) -> None:
        self._sim_cfg = sim_cfg
        self._orca_cfg = orca_cfg
        self._sims = [None] * batch_size
        self._robot_index = sim_cfg.n_humans  # the robot is added after the humans

    def reset(self, slot: int, state: CrowdState) -> None:
        sim = new_simulator(self._orca_cfg, self._sim_cfg.time_step_s)
        add_agents(sim, self._orca_cfg, state.human_pos[slot], state.human_vel[slot], state.human_radius[slot], state.human_v_pref[slot])
        if self._sim_cfg.robot_visible:
            add_agents(
                sim, self._orca_cfg, state.robot_pos[slot : slot + 1], state.robot_vel[slot : slot + 1],
                state.robot_radius[slot : slot + 1], state.robot_v_pref[slot : slot + 1],
            )
        self._sims[slot] = sim

    def velocities(self, state: CrowdState, active: np.ndarray) -> np.ndarray:
        """New human velocities (B, N, 2) for the slots where ``active`` is true; others keep theirs."""
        out = state.human_vel.copy()
        n = self._sim_cfg.n_humans
        if n == 0:
            return out
        pref = preferred_velocity(state.human_pos, state.human_goal, state.human_v_pref).tolist()
        visible = self._sim_cfg.robot_visible
        robot_pos = state.robot_pos.tolist()
        robot_vel = state.robot_vel.tolist()
        ri = self._robot_index
        for b in np.flatnonzero(active).tolist():
            sim = self._sims[b]
            if visible:
                sim.set_agent_position(ri, robot_pos[b])
                sim.set_agent_velocity(ri, robot_vel[b])
                sim.set_agent_pref_velocity(ri, robot_vel[b])
            pb = pref[b]
            for i in range(n):
                sim.set_agent_pref_velocity(i, pb[i])
            sim.do_step()
            out[b] = [sim.get_agent_velocity(i).to_tuple() for i in range(n)]
        return out


class ConstantVelocityHumans:
    """Humans that walk straight to their goals at v_pref and stop there (for tests)."""

    def __init__(self, sim_cfg: SimConfig, batch_size: int) -> None:
        self._dt = sim_cfg.time_step_s

    def reset(self, slot: int, state: CrowdState) -> None:
        pass

    def velocities(self, state: CrowdState, active: np.ndarray) -> np.ndarray:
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
