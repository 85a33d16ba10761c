"""Episodes of the ``[world]`` section: obstacle scenes and mixed crowds, validated as they are drawn.

Replayed recordings are read in :mod:`crowdplan.scenarios.recording`.

Validity, checked for every episode: nobody starts (or has a goal) within its
radius plus 0.1 m of an obstacle, no two starts or goals overlap (the paper's
rule), every goal-seeking human has a route to its goal, and the robot has a
route to its goal around the obstacles and the standing humans. A random scene
that fails is redrawn; a fixed scene that fails (a doorway narrower than the
robot, more humans than fit) is a one-line :class:`ScenarioError`.
"""

from __future__ import annotations

import numpy as np

from crowdplan.config import SimConfig, WorldConfig
from crowdplan.config.world import HUMAN_MODELS
from crowdplan.scenarios.base import ScenarioError, robot_start
from crowdplan.scenarios.recording import recording, scene_window
from crowdplan.scenarios.scenes import draw_standing, draw_start_goal, fixed_obstacles, random_boxes
from crowdplan.sim.obstacles import box, clearance, is_clear, segments_of
from crowdplan.sim.routes import RouteGraph, clear_path
from crowdplan.sim.state import EpisodeSpec

WALL_GAP_M = 0.1  # starts and goals keep this much beyond their radius from every obstacle
SCENE_TRIES = 50
PLACE_TRIES = 500
_STANDING, _REPLAY = HUMAN_MODELS.index("standing"), HUMAN_MODELS.index("replay")


def model_of_each(world: WorldConfig, sim: SimConfig, n: int) -> np.ndarray:
    """Model index of each human: the configured shares as whole counts (largest remainders), in list order."""
    if not world.human_models:
        return np.full(n, HUMAN_MODELS.index("orca" if sim.human_policy == "orca" else "constant_velocity"))
    exact = np.asarray(world.model_shares) * n
    counts = np.floor(exact).astype(int)
    for k in np.argsort(-(exact - counts), kind="stable")[: n - counts.sum()]:
        counts[k] += 1
    return np.repeat([HUMAN_MODELS.index(m) for m in world.human_models], counts)


_GRAPHS: dict[tuple[bytes, float], RouteGraph] = {}


def route_graph(obstacles, segs: np.ndarray, radius: float) -> RouteGraph:
    """The scene's route graph, reused across episodes of a fixed scene (building one takes ~0.1 s)."""
    key = (b"".join(np.asarray(v, dtype=float).tobytes() + b"|" for v in obstacles), float(radius))
    graph = _GRAPHS.get(key)
    if graph is None:
        if len(_GRAPHS) >= 16:
            _GRAPHS.clear()
        graph = _GRAPHS[key] = RouteGraph(obstacles, segs, radius)
    return graph


def _robot_start(rng: np.random.Generator, sim: SimConfig, world: WorldConfig, phase: str):
    if world.scene != "corridor" or phase != "train":
        return robot_start(rng, sim, phase)
    half = world.corridor_width_m / 2 - sim.robot_radius_m - WALL_GAP_M
    start = np.array([-sim.circle_radius_m, rng.uniform(-half, half)])
    goal = np.array([sim.circle_radius_m, rng.uniform(-half, half)])
    return (start, goal) if rng.random() < 0.5 else (goal, start)


def _obstacles(rng, sim: SimConfig, world: WorldConfig, robot_pos, robot_goal) -> list[np.ndarray]:
    """The scene's obstacles, with a route for the robot (random scenes are redrawn until one exists)."""
    fixed = fixed_obstacles(sim, world)
    for _ in range(SCENE_TRIES):
        obstacles = fixed + (
            random_boxes(rng, sim, world, np.stack([robot_pos, robot_goal]))
            if world.scene == "random_obstacles"
            else []
        )
        if _robot_route_ok(obstacles, sim.robot_radius_m, robot_pos, robot_goal):
            return obstacles
        if world.scene != "random_obstacles":
            break
    raise ScenarioError(
        f"the robot has no way from {robot_pos.round(2).tolist()} to {robot_goal.round(2).tolist()} in the "
        f"{world.scene} scene; widen the passages (world.door_width_m, world.corridor_width_m) or move world.obstacles"
    )


def _robot_passes(obstacles, standing, radius: float, start, goal) -> bool:
    """Whether the robot has a route around the obstacles and the standing humans (boxes round them).

    The scene's cached route usually misses the standing humans; only when it does not is a graph built.
    """
    route = route_graph(obstacles, segments_of(obstacles), radius).route(start, goal)
    extra = segments_of(standing)
    if route is not None:
        legs = np.concatenate([start[None], route])
        if clear_path(legs[:-1], legs[1:], radius, extra).all():
            return True
    return _robot_route_ok(obstacles + standing, radius, start, goal)


def _robot_route_ok(obstacles, radius: float, start, goal) -> bool:
    segs = segments_of(obstacles)
    if (clearance(np.stack([start, goal]), obstacles, segs) < radius + WALL_GAP_M).any():
        return False
    return route_graph(obstacles, segs, radius).route(start, goal) is not None


def sample_world_episode(rng: np.random.Generator, sim: SimConfig, world: WorldConfig, phase: str) -> EpisodeSpec:
    """Draw one episode of the configured scene and crowd."""
    robot_pos, robot_goal = _robot_start(rng, sim, world, phase)
    obstacles = _obstacles(rng, sim, world, robot_pos, robot_goal)
    n = sim.n_humans
    if world.human_radius_range:
        low, high = world.human_radius_range  # validated: [low, high]
        radius = rng.uniform(low, high, size=n)
    else:
        radius = np.full(n, rng.uniform(0.3, 0.5) if sim.randomize_human_radius else sim.human_radius_m)
    if world.human_v_pref_range:
        low, high = world.human_v_pref_range
        v_pref = rng.uniform(low, high, size=n)
    else:
        v_pref = np.full(n, sim.human_v_pref)
    model = model_of_each(world, sim, n)
    group = _groups(model, world.group_size)
    for i in range(n):
        v_pref[i] = v_pref[group[i]]  # a group walks at its first member's pace
    replay = np.flatnonzero(model == _REPLAY)
    if world.tracks_mode == "scene":  # validated: every human replays
        starts, goals, tracks = scene_window(rng, sim, world, robot_pos, robot_goal, radius)
        routes = [g[None].copy() for g in goals]
    else:
        starts, goals, routes, tracks = _placed(rng, sim, world, obstacles, robot_pos, robot_goal, radius, model, group)
    return EpisodeSpec(
        robot_pos=robot_pos,
        robot_goal=robot_goal,
        robot_radius_m=sim.robot_radius_m,
        robot_v_pref=sim.robot_v_pref,
        robot_theta=float(np.arctan2(*(robot_goal - robot_pos)[::-1])),
        human_pos=starts,
        human_goal=goals,
        human_radius_m=radius,
        human_v_pref=v_pref,
        obstacles=tuple(obstacles),
        human_model=model,
        human_waypoints=tuple(routes),
        human_tracks=tuple(tracks) if len(replay) else (),
        human_group=group,
    )


def _placed(rng, sim, world, obstacles, robot_pos, robot_goal, radius, model, group):
    """:func:`_place`, drawn again while standing humans block the robot's way."""
    replay = np.flatnonzero(model == _REPLAY)
    pool = ()
    if len(replay):
        pool = tuple(
            t for _, t in recording(world.tracks_file, world.tracks_frame_s, sim.time_step_s, world.tracks_centre)
        )
    for _ in range(SCENE_TRIES):
        starts, goals, routes, tracks = _place(
            rng, sim, world, obstacles, robot_pos, robot_goal, radius, model, group, pool
        )
        standing = [
            box(starts[i][0], starts[i][1], 2 * radius[i], 2 * radius[i]) for i in np.flatnonzero(model == _STANDING)
        ]
        if not standing or _robot_passes(obstacles, standing, sim.robot_radius_m, robot_pos, robot_goal):
            return starts, goals, routes, tracks
    raise ScenarioError("standing humans block the robot's way in every draw; use fewer standing humans")


def _groups(model: np.ndarray, size: int) -> np.ndarray:
    """Group id (its first member's index) of each human: runs of ``size`` humans of one model, never replayed."""
    group = np.arange(len(model))
    k = 0
    while k < len(model):
        end = k
        while end + 1 < len(model) and end + 1 - k < size and model[end + 1] == model[k] and model[k] != _REPLAY:
            end += 1
        group[k : end + 1] = k
        k = end + 1
    return group


def _place(rng, sim, world, obstacles, robot_pos, robot_goal, radius, model, group, pool):
    """Starts, goals, routes and replayed tracks of every human, rejection-sampled until valid.

    A replaying human takes a random track of ``pool`` from a random frame on, so
    that it starts clear of everyone placed before it.
    """
    segs = segments_of(obstacles)
    graph = route_graph(obstacles, segs, float(radius.max())) if len(radius) and len(segs) else None
    starts, goals, radii, routes = [robot_pos], [robot_goal], [sim.robot_radius_m], []
    n = len(model)
    tracks = [np.zeros((0, 2))] * n
    for i in range(n):
        leader = int(group[i])
        for attempt in range(PLACE_TRIES):
            if model[i] == _REPLAY:
                k = int(rng.integers(len(pool)))
                track = pool[k][int(rng.integers(len(pool[k]) - 1)) :]
                start, goal = track[0], track[-1]
            elif leader != i and attempt < PLACE_TRIES // 2:
                start, goal = _beside(
                    rng,
                    starts[leader + 1],
                    goals[leader + 1],
                    radius[leader] + radius[i] + sim.discomfort_dist_m + 0.05,
                    i - leader,
                )
            elif model[i] == _STANDING:
                start = draw_standing(rng, sim, world, radius[i])
                goal = start.copy()
            else:
                start, goal = draw_start_goal(rng, sim, world, radius[i])
            gap = np.asarray(radii) + radius[i] + sim.discomfort_dist_m
            if model[i] == _STANDING:  # nobody stands on the robot's start or goal
                gap[0] += 0.5
                if np.linalg.norm(start - robot_goal) < gap[0] or np.linalg.norm(start - robot_pos) < gap[0]:
                    continue
            if np.any(np.linalg.norm(np.asarray(starts) - start, axis=1) < gap):
                continue
            if model[i] == _REPLAY:  # recorded walkers go where they went: only their starts are checked
                starts.append(start)
                goals.append(goal)
                radii.append(radius[i])
                routes.append(goal[None].copy())
                tracks[i] = track
                break
            if np.any(np.linalg.norm(np.asarray(goals) - goal, axis=1) < gap):
                continue
            if not is_clear(np.stack([start, goal]), obstacles, segs, radius[i] + WALL_GAP_M):
                continue
            route = goal[None].copy() if graph is None or model[i] == _STANDING else graph.route(start, goal)
            if route is None:
                continue
            starts.append(start)
            goals.append(goal)
            radii.append(radius[i])
            routes.append(route)
            break
        else:
            raise ScenarioError(
                f"cannot place {n} humans in the {world.scene} scene (placed {i}); use fewer humans "
                "(sim.n_humans) or a roomier scene (sim.circle_radius_m, world.corridor_width_m)"
            )
    return np.asarray(starts[1:]).reshape(n, 2), np.asarray(goals[1:]).reshape(n, 2), routes, tracks


def _beside(rng, leader_start, leader_goal, spacing: float, rank: int):
    """A group member's start and goal: beside its leader's, across the direction of travel."""
    direction = leader_goal - leader_start
    length = float(np.linalg.norm(direction))
    if length < 1e-9:  # standing groups stand side by side
        direction, length = np.array([1.0, 0.0]), 1.0
    side = np.array([-direction[1], direction[0]]) / length
    sign = 1.0 if rank % 2 else -1.0
    offset = side * sign * spacing * ((rank + 1) // 2) + rng.uniform(-0.05, 0.05, size=2)
    return leader_start + offset, leader_goal + offset
