"""ORCA through RVO2 (the ``pyrvo`` wheel), behind two small functions.

Each batch slot keeps its own RVO2 simulator: RVO2's cost is dominated by
per-agent calls, so one shared simulator would save nothing, and separate ones
keep every episode bit-identical whether it runs alone or in a batch.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyrvo

from crowdplan.config import OrcaConfig


def new_simulator(cfg: OrcaConfig, time_step_s: float) -> pyrvo.RVOSimulator:
    """An empty RVO2 simulator with the field's usual agent defaults."""
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(float(time_step_s))
    sim.set_agent_defaults(
        cfg.neighbor_dist_m, cfg.max_neighbors, cfg.time_horizon_s, cfg.time_horizon_obst_s, 0.3, 1.0
    )
    return sim


def add_agents(
    sim: pyrvo.RVOSimulator,
    cfg: OrcaConfig,
    pos: np.ndarray,
    vel: np.ndarray,
    radius: np.ndarray,
    max_speed: np.ndarray,
) -> None:
    """Add agents (arrays of shape (K, 2) and (K,)) with radius + ``cfg.radius_margin_m``."""
    nd, mn, th, tho = cfg.neighbor_dist_m, cfg.max_neighbors, cfg.time_horizon_s, cfg.time_horizon_obst_s
    for p, v, r, s in zip(pos.tolist(), vel.tolist(), radius.tolist(), max_speed.tolist(), strict=True):
        sim.add_agent(p, nd, mn, th, tho, r + cfg.radius_margin_m, s, v)


def crowd_simulator(cfg: OrcaConfig, time_step_s: float, state, slot: int, robot_visible: bool) -> pyrvo.RVOSimulator:
    """A simulator of one slot's humans (agents 0..N-1) and, if visible, the robot (agent N).

    The robot agent only shows the humans where the robot is and how it moves: its own ORCA
    velocity is never read (the world moves the robot), so it needs no neighbours and no
    preferred velocity. Another agent's ORCA depends only on its neighbours' position,
    velocity and radius, so the humans' velocities are exactly as if it had them.
    """
    sim = new_simulator(cfg, time_step_s)
    add_agents(
        sim, cfg, state.human_pos[slot], state.human_vel[slot], state.human_radius[slot], state.human_v_pref[slot]
    )
    if robot_visible:
        one = slice(slot, slot + 1)
        add_agents(
            sim, cfg, state.robot_pos[one], state.robot_vel[one], state.robot_radius[one], state.robot_v_pref[one]
        )
        sim.set_agent_max_neighbors(state.human_pos.shape[1], 0)
    return sim


def one_step_velocities(
    cfg: OrcaConfig,
    time_step_s: float,
    pos: np.ndarray,
    vel: np.ndarray,
    radius: np.ndarray,
    max_speed: np.ndarray,
    pref_vel: np.ndarray,
    which: int | None = None,
    obstacles: Sequence[np.ndarray] = (),
) -> np.ndarray:
    """ORCA's new velocity for a set of agents from scratch (used by the ORCA robot policy).

    Args:
        which: return only this agent's velocity (shape (2,)); all (K, 2) if None.
        obstacles: static obstacles, each ``(V, 2)`` (polygons counter-clockwise), added as RVO2
            obstacles exactly as the ORCA humans' simulator adds them (:mod:`crowdplan.sim.crowd`).
    """
    sim = new_simulator(cfg, time_step_s)
    add_agents(sim, cfg, pos, vel, radius, max_speed)
    for vertices in obstacles:
        sim.add_obstacle(np.asarray(vertices, dtype=float).tolist())
    if len(obstacles):
        sim.process_obstacles()
    for i, pv in enumerate(pref_vel.tolist()):
        sim.set_agent_pref_velocity(i, pv)
    sim.do_step()
    if which is not None:
        return np.asarray(sim.get_agent_velocity(which).to_tuple())
    return np.array([sim.get_agent_velocity(i).to_tuple() for i in range(len(pos))])
