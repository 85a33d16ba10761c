"""A crowd whose humans each run their own behaviour model, among static obstacles (issue 17).

Models (``config.world.HUMAN_MODELS``): ORCA through RVO2 with RVO2's own
obstacles; the social force (:mod:`crowdplan.sim.social_force`); constant
velocity; standing; replaying a recorded track. Goal-seeking humans follow their
routes (:mod:`crowdplan.sim.routes`): each heads for the farthest waypoint it
can see. The paper's open world never comes here: :func:`make_humans` keeps the
original ORCA and constant-velocity classes for it, so its episodes stay
bit-identical.

All humans are RVO2 agents, so ORCA humans see the others (and the visible
robot) move; the non-ORCA ones are only shown to RVO2 (position and velocity
set every step, no neighbours), like the robot in
:class:`~crowdplan.sim.humans.OrcaHumans`.
"""

from __future__ import annotations

import math

import numpy as np
import pyrvo

from crowdplan.config import OrcaConfig, SimConfig
from crowdplan.config.world import HUMAN_MODELS
from crowdplan.sim import social_force
from crowdplan.sim.geometry import preferred_velocity
from crowdplan.sim.orca import crowd_simulator
from crowdplan.sim.routes import clear_path, keep_out_of_walls
from crowdplan.sim.state import CrowdState, EpisodeSpec
from crowdplan.types import ABSENT_RADIUS

APPEAR_CLEARANCE_M = 1.0  # a replayed pedestrian does not come into view closer than this to the robot's surface

ORCA, SOCIAL_FORCE, CONSTANT_VELOCITY, STANDING, REPLAY = (
    HUMAN_MODELS.index(m) for m in ("orca", "social_force", "constant_velocity", "standing", "replay")
)


class _Slot:
    """What one episode's humans need between steps."""

    def __init__(self, spec: EpisodeSpec, default_model: int, segments: np.ndarray) -> None:
        n = spec.n_humans
        self.model = np.full(n, default_model) if spec.human_model is None else np.asarray(spec.human_model)
        self.routes = list(spec.human_waypoints) or [g[None].copy() for g in spec.human_goal]
        self.next = np.zeros(n, dtype=int)  # index of the waypoint each human heads for
        self.tracks = list(spec.human_tracks) or [np.zeros((0, 2))] * n
        self.segments = segments
        self.radius = np.array(spec.human_radius_m, dtype=float)
        # A replayed scene's tracks have a row per step, NaN while the pedestrian is absent (None: always present).
        scene = any(len(t) and np.isnan(t[:, 0]).any() for t in self.tracks)
        self.present = np.stack([np.isfinite(t[:, 0]) for t in self.tracks]) if scene else None
        self.shown = np.zeros(n, dtype=bool)  # a replayed scene's pedestrians in the world now
        self.sim: pyrvo.RVOSimulator | None = None


class MixedHumans:
    """Humans of several behaviour models, possibly among obstacles, over a batch of episodes."""

    def __init__(self, sim_cfg: SimConfig, orca_cfg: OrcaConfig, batch_size: int) -> None:
        self._sim_cfg, self._orca_cfg = sim_cfg, orca_cfg
        self._n = sim_cfg.n_humans
        self._visible = sim_cfg.robot_visible
        self._dt = sim_cfg.time_step_s
        self._default = ORCA if sim_cfg.human_policy == "orca" else CONSTANT_VELOCITY
        self._slots: list[_Slot | None] = [None] * batch_size

    def reset(self, slot: int, state: CrowdState, spec: EpisodeSpec | None = None) -> None:
        if spec is None:
            raise ValueError("MixedHumans needs the episode spec at reset")
        data = _Slot(spec, self._default, state.slot_segments(slot))
        if np.any(data.model == ORCA):
            sim = crowd_simulator(self._orca_cfg, self._dt, state, slot, self._visible)
            for i in np.flatnonzero(data.model != ORCA).tolist():
                sim.set_agent_max_neighbors(i, 0)
            for vertices in spec.obstacles:
                sim.add_obstacle(np.asarray(vertices, dtype=float).tolist())
            if spec.obstacles:
                sim.process_obstacles()
            data.sim = sim
        self._slots[slot] = data

    def _targets(self, data: _Slot, pos: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each human's current waypoint and whether it is the route's last (its goal)."""
        for _ in range(4):  # skip waypoints already in sight (a few per step at most)
            last = np.array([len(r) - 1 for r in data.routes])
            can = np.flatnonzero(data.next < last)
            if not len(can):
                break
            ahead = np.stack([data.routes[i][data.next[i] + 1] for i in can])
            here = np.stack([data.routes[i][data.next[i]] for i in can])
            seen = clear_path(pos[can], ahead, radius[can], data.segments)
            near = np.linalg.norm(pos[can] - here, axis=1) < 0.3
            move = seen | near
            if not move.any():
                break
            data.next[can[move]] += 1
        target = np.stack([data.routes[i][data.next[i]] for i in range(len(data.routes))])
        final = data.next == np.array([len(r) - 1 for r in data.routes])
        return target, final

    def _slot_velocities(self, b: int, s: CrowdState) -> np.ndarray:
        data, dt, n = self._slots[b], self._dt, self._n
        if data is None:
            raise RuntimeError(f"MixedHumans slot {b} was stepped before its reset")
        pos, vel, radius, v_pref = s.human_pos[b], s.human_vel[b], s.human_radius[b], s.human_v_pref[b]
        target, final = self._targets(data, pos, radius)
        # Toward the goal: CrowdNav's slowing preference; toward an intermediate waypoint: full speed.
        pref = preferred_velocity(pos, target, v_pref)
        delta = target - pos
        dist = np.linalg.norm(delta, axis=1)
        full = np.divide(delta, dist[:, None], out=np.zeros_like(delta), where=dist[:, None] > 1e-9) * v_pref[:, None]
        pref = np.where(final[:, None], pref, full)
        out = np.zeros((n, 2))
        model = data.model
        if data.sim is not None:
            sim = data.sim
            for i in range(n):
                sim.set_agent_position(i, pos[i].tolist())
                sim.set_agent_velocity(i, vel[i].tolist())
                sim.set_agent_pref_velocity(i, pref[i].tolist() if model[i] == ORCA else [0.0, 0.0])
            if self._visible:
                sim.set_agent_position(n, s.robot_pos[b].tolist())
                sim.set_agent_velocity(n, s.robot_vel[b].tolist())
            sim.do_step()
            for i in np.flatnonzero(model == ORCA).tolist():
                out[i] = sim.get_agent_velocity(i).to_tuple()
        sf = np.flatnonzero(model == SOCIAL_FORCE)
        if len(sf):
            rest = np.flatnonzero(model != SOCIAL_FORCE)
            o_pos, o_vel, o_rad = pos[rest], vel[rest], radius[rest]
            if self._visible:
                o_pos = np.concatenate([o_pos, s.robot_pos[b : b + 1]])
                o_vel = np.concatenate([o_vel, s.robot_vel[b : b + 1]])
                o_rad = np.concatenate([o_rad, s.robot_radius[b : b + 1]])
            out[sf] = social_force.step_velocities(
                pos[sf], vel[sf], pref[sf], radius[sf], v_pref[sf], o_pos, o_vel, o_rad, data.segments, dt
            )
        cv = np.flatnonzero(model == CONSTANT_VELOCITY)
        # Constant velocity reaches its goal exactly rather than overshooting it.
        step_cap = np.minimum(v_pref[cv], dist[cv] / dt)
        out[cv] = (
            np.divide(delta[cv], dist[cv, None], out=np.zeros((len(cv), 2)), where=dist[cv, None] > 1e-9)
            * step_cap[:, None]
        )
        walkers = np.flatnonzero((model == SOCIAL_FORCE) | (model == CONSTANT_VELOCITY))
        out[walkers] = keep_out_of_walls(pos[walkers], out[walkers], radius[walkers], data.segments, dt)
        k = int(round(float(s.time_s[b]) / dt))
        for i in np.flatnonzero(model == REPLAY).tolist():
            track = data.tracks[i]
            if k + 1 < len(track):
                v = (track[k + 1] - track[k]) / dt
                if not math.isnan(v[0]):  # NaN: absent now or next step, so it waits where it comes or went
                    out[i] = v
        return out

    def apply_presence(self, state: CrowdState, slots, steps: np.ndarray) -> None:
        """Who of a replayed scene is in the world at each slot's step: the others get :data:`ABSENT_RADIUS`.

        A pedestrian is there while its track has a row, except that one who would
        come into view within :data:`APPEAR_CLEARANCE_M` of the robot's surface waits,
        out of the world, until it is farther (the recording's tracker found it late;
        the robot could not have avoided it). While it waits its position follows its
        track, so it comes in where the recording has it.
        """
        for b in slots:
            data = self._slots[b]
            if data is None or data.present is None:
                continue
            k = min(int(steps[b]), data.present.shape[1] - 1)
            tracked = data.present[:, k]
            waiting = np.flatnonzero(tracked & ~data.shown)
            if len(waiting):
                at = np.stack([data.tracks[i][k] for i in waiting.tolist()])
                gap = np.hypot(*(at - state.robot_pos[b]).T) - state.robot_radius[b] - data.radius[waiting]
                clear = gap >= APPEAR_CLEARANCE_M
                data.shown[waiting[clear]] = True
                state.human_pos[b, waiting[~clear]] = at[~clear]
                state.human_vel[b, waiting[~clear]] = 0.0
            data.shown &= tracked
            state.human_radius[b] = np.where(data.shown, data.radius, ABSENT_RADIUS)

    def velocities(self, state: CrowdState, active: np.ndarray, all_active: bool | None = None) -> np.ndarray:
        out = state.human_vel.copy()
        if self._n == 0:
            return out
        for b in np.flatnonzero(active).tolist():
            out[b] = self._slot_velocities(b, state)
        return out
