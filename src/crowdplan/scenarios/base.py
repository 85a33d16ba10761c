"""Scenario dispatch, robot placement and the indexed seed streams."""

from __future__ import annotations

import numpy as np

from crowdplan.config import SimConfig, WorldConfig
from crowdplan.errors import CrowdplanError
from crowdplan.sim.state import EpisodeSpec

PHASES = {"val": 0, "test": 1, "train": 2}


class ScenarioError(CrowdplanError):
    """The scenario cannot be built as configured (e.g. too many humans for the space)."""


def case_rng(phase: str, index: int, seed: int = 0) -> np.random.Generator:
    """The generator of case ``index`` of a phase.

    Streams are keyed by ``(phase, seed, index)`` through a SeedSequence, so
    validation, test and training cases are disjoint by construction and test
    cases do not depend on the training seed (pass ``seed=0`` for them).
    """
    if phase not in PHASES:
        raise ValueError(f"unknown phase {phase!r}; use one of {', '.join(PHASES)}")
    return np.random.default_rng(np.random.SeedSequence([PHASES[phase], seed, index]))


def disc_point(rng: np.random.Generator, radius_m: float, min_radius_m: float) -> np.ndarray:
    """A point uniform in area over the ring ``min_radius_m <= |p| <= radius_m`` (§IV.B "within the circle").

    Uniform in area means a density of |p| proportional to |p|: rho = sqrt(U(min^2, R^2)).
    The inner bound keeps an agent whose start is the goal's mirror from starting on its goal.
    """
    angle = rng.uniform(0.0, 2.0 * np.pi)
    rho = np.sqrt(rng.uniform(min_radius_m**2, radius_m**2))
    return np.array([rho * np.cos(angle), rho * np.sin(angle)])


def uses_disc(cfg: SimConfig, phase: str) -> bool:
    """Whether this episode draws §IV.B's disc goals (training episodes with ``sim.train_positions = "disc"``)."""
    return phase == "train" and cfg.train_positions == "disc"


def robot_start(rng: np.random.Generator, cfg: SimConfig, phase: str) -> tuple[np.ndarray, np.ndarray]:
    """Robot start and goal: fixed (-R, 0) -> (R, 0) for val/test (§IV.C); random antipodal for training (§IV.B).

    Training draws the start on the circle, or with ``sim.train_positions = "disc"`` the goal
    anywhere in the disc at least one robot radius from the centre and the start opposite it.
    """
    r = cfg.circle_radius_m
    if uses_disc(cfg, phase):
        goal = disc_point(rng, r, cfg.robot_radius_m)
        return -goal, goal
    if phase == "train":
        angle = rng.uniform(0.0, 2.0 * np.pi)
        start = np.array([r * np.cos(angle), r * np.sin(angle)])
        return start, -start
    return np.array([-r, 0.0]), np.array([r, 0.0])


def sample_episode(
    rng: np.random.Generator, cfg: SimConfig, phase: str = "test", world: WorldConfig | None = None
) -> EpisodeSpec:
    """Draw one episode of ``cfg.scenario``; a non-default ``world`` draws its scene and crowd instead."""
    from crowdplan.scenarios import circle_crossing, crowd, square_crossing

    if world is not None and not world.is_default:
        if cfg.train_positions != "circle":
            raise ScenarioError(
                f"sim.train_positions={cfg.train_positions!r} is for the paper's world only; "
                'set sim.train_positions = "circle" or leave [world] at its defaults'
            )
        return crowd.sample_world_episode(rng, cfg, world, phase)

    robot_pos, robot_goal = robot_start(rng, cfg, phase)
    n = cfg.n_humans
    radius = rng.uniform(0.3, 0.5) if cfg.randomize_human_radius else cfg.human_radius_m
    human_radius = np.full(n, radius)
    sampler = {"circle_crossing": circle_crossing.sample_humans, "square_crossing": square_crossing.sample_humans}[
        cfg.scenario
    ]
    if uses_disc(cfg, phase):
        sampler = circle_crossing.sample_humans_in_disc
    human_pos, human_goal = sampler(rng, cfg, robot_pos, robot_goal, human_radius)
    theta = float(np.arctan2(*(robot_goal - robot_pos)[::-1]))
    return EpisodeSpec(
        robot_pos=robot_pos,
        robot_goal=robot_goal,
        robot_radius_m=cfg.robot_radius_m,
        robot_v_pref=cfg.robot_v_pref,
        robot_theta=theta,
        human_pos=human_pos,
        human_goal=human_goal,
        human_radius_m=human_radius,
        human_v_pref=np.full(n, cfg.human_v_pref),
    )


def place_without_overlap(
    draw,
    rng: np.random.Generator,
    cfg: SimConfig,
    robot_pos,
    robot_goal,
    human_radius,
    where: str,
    max_tries: int = 2000,
) -> tuple[np.ndarray, np.ndarray]:
    """Rejection-sample starts and goals so no two agents' starts (or goals) are too close.

    Two agents are too close when their centres are nearer than the sum of
    their radii plus the discomfort distance (CrowdNav's rule).
    """
    n = len(human_radius)
    starts = [np.asarray(robot_pos, dtype=float)]
    goals = [np.asarray(robot_goal, dtype=float)]
    radii = [cfg.robot_radius_m]
    for i in range(n):
        for _ in range(max_tries):
            start, goal = draw(rng)
            gap = np.asarray(radii) + human_radius[i] + cfg.discomfort_dist_m
            if np.all(np.linalg.norm(np.asarray(starts) - start, axis=1) >= gap) and np.all(
                np.linalg.norm(np.asarray(goals) - goal, axis=1) >= gap
            ):
                starts.append(start)
                goals.append(goal)
                radii.append(human_radius[i])
                break
        else:
            raise ScenarioError(
                f"cannot place {n} humans without overlap in {where} (placed {i}); "
                "use fewer humans or a larger scene (sim.circle_radius_m / sim.square_width_m)"
            )
    return np.asarray(starts[1:]).reshape(n, 2), np.asarray(goals[1:]).reshape(n, 2)
