"""The one episode loop, used by demonstrations, training, evaluation and rendering.

Episodes run in B slots of a :class:`~crowdplan.sim.CrowdWorld`; when one ends
the next queued case takes its slot. Every episode is recorded in full
(states of all agents at every step, actions, rewards and policy extras), so
metrics, figures and training data all come from the same records.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from crowdplan.config import Config
from crowdplan.envs.observation import n_observed_obstacles
from crowdplan.envs.rewards import TERMS, goal_distance, reward_terms, step_discount, total_reward
from crowdplan.policies.base import Observation, Policy
from crowdplan.scenarios import case_rng, sample_episode
from crowdplan.sim import CrowdWorld
from crowdplan.types import HUMAN_DIM, R_GX, R_GY, R_PX, R_PY, R_VPREF, Outcome


@dataclass(frozen=True)
class Case:
    """An indexed episode: ``(phase, index, seed)`` always draws the same crowd."""

    phase: str
    index: int
    seed: int = 0


@dataclass
class EpisodeRecord:
    """Everything that happened in one episode. T is the number of steps."""

    case: Case
    robot: np.ndarray  # (T+1, 9) robot full states, initial state first
    humans: np.ndarray  # (T+1, N, 5) human observable states
    human_goals: np.ndarray  # (N, 2)
    velocities: np.ndarray  # (T, 2) robot actions
    action_index: np.ndarray  # (T,) discrete action indices, -1 for continuous actions
    rewards: np.ndarray  # (T,)
    reward_terms: dict[str, np.ndarray]  # name -> (T,)
    min_separation_m: np.ndarray  # (T,)
    outcome: Outcome
    time_s: float
    time_step_s: float
    extras: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (T, ...)
    obstacle_segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))  # (M, 2, 2) static edges

    @property
    def steps(self) -> int:
        return int(self.rewards.shape[0])


@dataclass
class _Buffer:
    case: Case
    goals: np.ndarray
    order: int
    robot: list = field(default_factory=list)
    humans: list = field(default_factory=list)
    vel: list = field(default_factory=list)
    index: list = field(default_factory=list)
    terms: list = field(default_factory=list)
    dmin: list = field(default_factory=list)
    extras: list = field(default_factory=list)


@dataclass
class RolloutStats:
    """Wall-clock time spent inside ``policy.act`` and the number of decisions it made."""

    decision_time_s: float = 0.0
    decisions: int = 0

    @property
    def seconds_per_decision(self) -> float:
        return self.decision_time_s / max(self.decisions, 1)


def run_episodes(
    cfg: Config,
    policy: Policy,
    cases: Iterable[Case],
    rng: np.random.Generator,
    batch_size: int = 1,
    on_episode: Callable[[EpisodeRecord], None] | None = None,
    stats: RolloutStats | None = None,
) -> list[EpisodeRecord]:
    """Run the given cases to completion with ``policy`` and return their records in order.

    Args:
        cfg: configuration (world, ORCA and reward settings are used).
        policy: the robot policy.
        cases: the episodes to run.
        rng: the policy's source of randomness (sampling, exploration).
        batch_size: number of episodes stepped at once.
        on_episode: called with each record as soon as its episode ends (progress, training).
        stats: accumulates decision timing when given.
    """
    queue = list(cases)
    if not queue:
        return []
    b = min(batch_size, len(queue))
    world = CrowdWorld(cfg.sim, cfg.orca, b, cfg.world)
    dt, dd = cfg.sim.time_step_s, cfg.sim.discomfort_dist_m
    n_obstacles = n_observed_obstacles(cfg.world)
    buffers: list[_Buffer | None] = [None] * b
    maps: list[tuple[np.ndarray, ...]] = [()] * b  # each slot's static obstacles (the robot knows the map)
    results: dict[int, EpisodeRecord] = {}
    next_case = 0

    def start(slot: int) -> None:
        nonlocal next_case
        if next_case >= len(queue):
            buffers[slot] = None
            return
        case = queue[next_case]
        spec = sample_episode(case_rng(case.phase, case.index, case.seed), cfg.sim, case.phase, cfg.world)
        world.reset(slot, spec)
        maps[slot] = tuple(spec.obstacles)
        buffers[slot] = _Buffer(case=case, goals=spec.human_goal.copy(), order=next_case)
        next_case += 1

    for slot in range(b):
        start(slot)

    while True:
        active = np.array([buf is not None for buf in buffers])
        if not active.any():
            break
        rows = np.flatnonzero(active)
        robot_all = world.state.robot_full()
        humans_all = world.state.humans_observable()
        obstacles, shapes, mask = None, None, None
        if n_obstacles:
            obstacles, mask = world.state.obstacle_entities(n_obstacles)
            obstacles, mask = obstacles[rows], mask[rows]
        if cfg.world.has_obstacles:
            shapes = tuple(maps[slot] for slot in rows.tolist())
        obs = Observation(robot_all[rows], humans_all[rows], dt, cfg.sim.turn_limit, obstacles, shapes, mask)
        t0 = time.perf_counter()
        out = policy.act(obs, rng)
        if stats is not None:
            stats.decision_time_s += time.perf_counter() - t0
            stats.decisions += len(rows)
        vel = np.zeros((b, 2))
        vel[rows] = out.velocities
        events = world.step(vel)
        terms = reward_terms(
            cfg.reward,
            events.min_separation_m,
            events.collision,
            events.reached_goal,
            events.timeout,
            dd,
            dt,
            goal_dist_m=goal_distance(robot_all[:, R_PX : R_PY + 1], robot_all[:, R_GX : R_GY + 1]),
            next_goal_dist_m=goal_distance(world.state.robot_pos, world.state.robot_goal),
            discount=step_discount(cfg.reward, dt, robot_all[:, R_VPREF]),
        )
        for j, slot in enumerate(rows.tolist()):
            buf = buffers[slot]
            assert buf is not None  # every stepped slot holds an episode
            buf.robot.append(robot_all[slot])
            buf.humans.append(humans_all[slot])
            buf.vel.append(vel[slot])
            buf.index.append(int(out.action_index[j]))
            buf.terms.append([float(terms[k][slot]) for k in TERMS])
            buf.dmin.append(float(events.min_separation_m[slot]))
            buf.extras.append({k: v[j] for k, v in out.extras.items()})
            if world.done[slot]:
                if events.collision[slot]:
                    outcome = Outcome.COLLISION
                elif events.reached_goal[slot]:
                    outcome = Outcome.SUCCESS
                else:
                    outcome = Outcome.TIMEOUT
                rec = _finish(buf, world, slot, outcome, dt)
                results[buf.order] = rec
                if on_episode is not None:
                    on_episode(rec)
                start(slot)
    return [results[i] for i in range(len(queue))]


def _finish(buf: _Buffer, world: CrowdWorld, slot: int, outcome: Outcome, dt: float) -> EpisodeRecord:
    s = world.state
    buf.robot.append(s.robot_full()[slot])
    buf.humans.append(s.humans_observable()[slot])
    terms_arr = np.asarray(buf.terms, dtype=float).reshape(-1, len(TERMS))
    terms = {k: terms_arr[:, i] for i, k in enumerate(TERMS)}
    extras: dict[str, np.ndarray] = {}
    if buf.extras and buf.extras[0]:
        extras = {k: np.stack([e[k] for e in buf.extras]) for k in buf.extras[0]}
    return EpisodeRecord(
        case=buf.case,
        robot=np.asarray(buf.robot),
        humans=np.asarray(buf.humans).reshape(len(buf.robot), world.n_humans, HUMAN_DIM),
        human_goals=buf.goals,
        velocities=np.asarray(buf.vel),
        action_index=np.asarray(buf.index, dtype=np.int64),
        rewards=total_reward(terms),
        reward_terms=terms,
        min_separation_m=np.asarray(buf.dmin),
        outcome=outcome,
        time_s=float(world.steps[slot] * dt),
        time_step_s=dt,
        extras=extras,
        obstacle_segments=world.state.slot_segments(slot).copy(),
    )


def cases_for(phase: str, count: int, start: int = 0, seed: int = 0) -> Sequence[Case]:
    """Cases ``start .. start+count-1`` of a phase."""
    return [Case(phase, i, seed) for i in range(start, start + count)]
