"""Scenes with static obstacles (issue 17): their fixed layouts and where agents may start.

- ``corridor``: a closed corridor ``world.corridor_width_m`` wide and 2 R + 2 m long
  along the x axis, and a cross wall at x = 0 with a doorway of
  ``world.door_width_m`` at y = 0, the only way from one half to the other;
- ``room``: walls round a square of half-width ``sim.circle_radius_m + 1``, four
  pillars and a table in the middle of the robot's straight line;
- ``random_obstacles``: circle crossing with ``world.n_random_obstacles`` boxes
  drawn inside the circle;
- ``open``: no scene obstacles (``world.obstacles`` still adds any listed).

The robot keeps the paper's protocol in every scene: (-R, 0) -> (R, 0) for
validation and test cases, R = ``sim.circle_radius_m``.
"""

from __future__ import annotations

import numpy as np

from crowdplan.config import SimConfig, WorldConfig
from crowdplan.sim.obstacles import as_obstacle, box

PILLAR_M = 0.5  # side of the room's square pillars
TABLE_M = (1.6, 0.8)  # the room's table: along x, along y


def fixed_obstacles(sim: SimConfig, world: WorldConfig) -> list[np.ndarray]:
    """The scene's own obstacles plus ``world.obstacles``."""
    r = sim.circle_radius_m
    out: list[np.ndarray] = []
    if world.scene == "corridor":
        half, end, door = world.corridor_width_m / 2, r + 1.0, world.door_width_m / 2
        corners = [[-end, -half], [end, -half], [end, half], [-end, half]]  # closed: the doorway is the only way
        out += [np.array([corners[k], corners[(k + 1) % 4]]) for k in range(4)]
        if door < half:
            out += [np.array([[0.0, -half], [0.0, -door]]), np.array([[0.0, door], [0.0, half]])]
    elif world.scene == "room":
        h = r + 1.0
        corners = [[-h, -h], [h, -h], [h, h], [-h, h]]
        out += [np.array([corners[k], corners[(k + 1) % 4]]) for k in range(4)]
        p = r / 2
        out += [box(x, y, PILLAR_M, PILLAR_M) for x in (-p, p) for y in (-p, p)]
        out.append(box(0.0, 0.0, *TABLE_M))
    out += [as_obstacle(v) for v in world.obstacles]
    return out


def random_boxes(rng: np.random.Generator, sim: SimConfig, world: WorldConfig, keep_clear: np.ndarray) -> list:
    """``world.n_random_obstacles`` boxes inside the circle, apart from each other and from ``keep_clear`` points."""
    r, (lo, hi) = sim.circle_radius_m, world.obstacle_size_m
    boxes: list[tuple[np.ndarray, float]] = []
    for _ in range(world.n_random_obstacles):
        for _ in range(200):
            w, h = rng.uniform(lo, hi, size=2)
            radius = float(np.hypot(w, h)) / 2
            rho, angle = (r - 1.0) * np.sqrt(rng.random()), rng.uniform(0.0, 2.0 * np.pi)
            centre = np.array([rho * np.cos(angle), rho * np.sin(angle)])
            gap_points = np.linalg.norm(keep_clear - centre, axis=1).min() - radius
            gap_boxes = min((np.linalg.norm(c - centre) - radius - cr for c, cr in boxes), default=np.inf)
            if gap_points > 1.0 and gap_boxes > 0.8:  # room for a 0.6 m disc to pass between boxes
                boxes.append((centre, radius))
                break
        else:
            break  # no room for more; the route checks decide whether the scene is usable
    out = []
    for centre, radius in boxes:
        side = radius * np.sqrt(2.0)
        out.append(box(float(centre[0]), float(centre[1]), side, side))
    return out


def draw_start_goal(rng: np.random.Generator, sim: SimConfig, world: WorldConfig, radius: float):
    """One goal-seeking human's start and goal for the scene (before obstacle and overlap checks)."""
    r = sim.circle_radius_m
    if world.scene == "corridor":
        half = world.corridor_width_m / 2 - radius - 0.1
        side = 1.0 if rng.random() > 0.5 else -1.0
        start = np.array([side * rng.uniform(0.5, r + 0.5), rng.uniform(-half, half)])
        goal = np.array([-side * rng.uniform(0.5, r + 0.5), rng.uniform(-half, half)])
        return start, goal
    if world.scene == "room":
        half = r + 1.0 - radius - 0.1
        side = 1.0 if rng.random() > 0.5 else -1.0
        start = np.array([side * rng.uniform(0.0, half), rng.uniform(-half, half)])
        goal = np.array([-side * rng.uniform(0.0, half), rng.uniform(-half, half)])
        return start, goal
    if world.scene == "open" and sim.scenario == "square_crossing":
        w = sim.square_width_m
        side = 1.0 if rng.random() > 0.5 else -1.0
        start = np.array([side * rng.random() * w / 2, (rng.random() - 0.5) * w])
        goal = np.array([-side * rng.random() * w / 2, (rng.random() - 0.5) * w])
        return start, goal
    angle = rng.uniform(0.0, 2.0 * np.pi)
    start = np.array([r * np.cos(angle), r * np.sin(angle)]) + rng.uniform(
        -sim.position_noise_m, sim.position_noise_m, size=2
    )
    return start, -start


def draw_standing(rng: np.random.Generator, sim: SimConfig, world: WorldConfig, radius: float) -> np.ndarray:
    """Where a standing human stands: anywhere inside the scene's crossing area."""
    r = sim.circle_radius_m
    if world.scene == "corridor":
        half = world.corridor_width_m / 2 - radius - 0.1
        return np.array([rng.uniform(-r, r), rng.uniform(-half, half)])
    if world.scene == "room":
        return rng.uniform(-r, r, size=2)
    rho, angle = (r - 0.5) * np.sqrt(rng.random()), rng.uniform(0.0, 2.0 * np.pi)
    return np.array([rho * np.cos(angle), rho * np.sin(angle)])
