"""The ``[world]`` section: static obstacles, scenes and human behaviour models (issue 17).

Every default leaves the world as the paper's: no obstacles, every human runs
``sim.human_policy`` at ``sim.human_v_pref`` with ``sim.human_radius_m``, so a
config without ``[world]`` draws bit-identical episodes. See docs/world.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from crowdplan.config.limits import MAX_RADIUS_M, MAX_SCENE_M, MAX_SPEED_MPS, ConfigValueError

SCENES = ("open", "corridor", "room", "random_obstacles")
HUMAN_MODELS = ("orca", "social_force", "constant_velocity", "standing", "replay")
TRACKS_MODES = ("walkers", "scene")


def _check(cond: bool, key: str, msg: str) -> None:
    if not cond:
        raise ConfigValueError(f"world.{key}: {msg}")


def _check_range(value: tuple[float, ...], key: str, most: float) -> None:
    _check(len(value) in (0, 2), key, "give two numbers [low, high] or an empty list")
    if value:
        lo, hi = value
        _check(math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi, key, "needs 0 < low <= high")
        _check(hi <= most, key, f"high must be at most {most:g}")


@dataclass(frozen=True)
class WorldConfig:
    """Obstacles, scene and crowd make-up; the defaults are the paper's open world of ORCA humans."""

    scene: str = "open"  # open: sim.scenario's crossing | corridor (doorway) | room (pillars, table) | random_obstacles
    obstacles: tuple[tuple[float, ...], ...] = ()  # extra obstacles, each a flat [x0, y0, x1, y1, ...]: 2 vertices
    # are a line segment, 3 or more a polygon
    n_random_obstacles: int = 4  # random_obstacles: boxes placed inside the crossing circle
    obstacle_size_m: tuple[float, ...] = (0.4, 1.2)  # random_obstacles: [low, high] box side lengths
    corridor_width_m: float = 4.0  # corridor: distance between its two walls
    door_width_m: float = 1.2  # corridor: width of the doorway in the cross wall at x = 0
    observed_obstacles: int = 4  # obstacle edges (nearest first) in the structured observation; 0: none
    human_models: tuple[str, ...] = ()  # per-human behaviours; empty: sim.human_policy for every human
    model_shares: tuple[float, ...] = ()  # share of the crowd per human_models entry (sum 1); one model: [1.0]
    human_v_pref_range: tuple[float, ...] = ()  # [low, high]: each human's v_pref ~ U; empty: sim.human_v_pref
    human_radius_range: tuple[float, ...] = ()  # [low, high]: each human's radius ~ U; empty: sim settings
    group_size: int = 1  # humans walk in groups of this many (same speed, side by side, one goal); 1: alone
    tracks_file: str = ""  # replay humans: ETH/UCY text file (frame, id, x, y); empty: the shipped example
    tracks_frame_s: float = 0.4  # replay humans: seconds between frames of tracks_file (ETH/UCY: 0.4)
    tracks_centre: bool = False  # replay humans: move the tracks' bounding box to be centred on (0, 0), the crossing's
    # centre (recordings are in their camera's frame); false: as recorded
    tracks_mode: str = "walkers"  # replay humans: walkers (each an independent track from a random frame) | scene
    # (the recording as it happened from a random frame: walkers come and leave; every human must replay)

    def __post_init__(self) -> None:
        _check(self.scene in SCENES, "scene", f"{self.scene!r} is not one of {', '.join(SCENES)}")
        for k, poly in enumerate(self.obstacles):
            _check(
                len(poly) >= 4 and len(poly) % 2 == 0 and all(math.isfinite(v) for v in poly),
                f"obstacles[{k}]",
                "needs an even number (>= 4) of finite coordinates [x0, y0, x1, y1, ...]",
            )
            _check(
                all(abs(v) <= MAX_SCENE_M for v in poly),
                f"obstacles[{k}]",
                f"coordinates lie within +-{MAX_SCENE_M:g} m",
            )
        _check(len(self.obstacles) <= 200, "obstacles", "at most 200 obstacles")
        _check(0 <= self.n_random_obstacles <= 50, "n_random_obstacles", "must be between 0 and 50")
        _check_range(self.obstacle_size_m, "obstacle_size_m", MAX_SCENE_M)
        _check(len(self.obstacle_size_m) == 2, "obstacle_size_m", "give two numbers [low, high]")
        _check(0 < self.corridor_width_m <= 50, "corridor_width_m", "must lie in (0, 50]")
        _check(0 < self.door_width_m <= self.corridor_width_m, "door_width_m", "must lie in (0, corridor_width_m]")
        _check(0 <= self.observed_obstacles <= 64, "observed_obstacles", "must be between 0 and 64")
        for name in self.human_models:
            _check(name in HUMAN_MODELS, "human_models", f"{name!r} is not one of {', '.join(HUMAN_MODELS)}")
        _check(len(set(self.human_models)) == len(self.human_models), "human_models", "lists a model twice")
        if len(self.human_models) == 1 and not self.model_shares:  # one model is the whole crowd
            object.__setattr__(self, "model_shares", (1.0,))
        _check(
            len(self.model_shares) == len(self.human_models),
            "model_shares",
            f"give one share per entry of world.human_models ({len(self.human_models)})",
        )
        if self.model_shares:
            _check(all(s >= 0 for s in self.model_shares), "model_shares", "shares must be non-negative")
            _check(abs(sum(self.model_shares) - 1.0) < 1e-6, "model_shares", "shares must sum to 1")
        _check_range(self.human_v_pref_range, "human_v_pref_range", MAX_SPEED_MPS)
        _check_range(self.human_radius_range, "human_radius_range", MAX_RADIUS_M)
        _check(1 <= self.group_size <= 5, "group_size", "must be between 1 and 5")
        _check(0 < self.tracks_frame_s <= 60, "tracks_frame_s", "must lie in (0, 60] seconds")
        _check(self.tracks_mode in TRACKS_MODES, "tracks_mode", f"{self.tracks_mode!r} is not one of walkers, scene")
        _check(
            self.tracks_mode != "scene" or self.human_models == ("replay",),
            "tracks_mode",
            'a replayed scene is the whole crowd; set world.human_models = ["replay"]',
        )

    @property
    def is_default(self) -> bool:
        """Whether this is the paper's world (the simulator then takes its original, bit-identical path)."""
        return self == WorldConfig()

    @property
    def has_obstacles(self) -> bool:
        return self.scene != "open" or bool(self.obstacles)
