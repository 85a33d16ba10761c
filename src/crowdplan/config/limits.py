"""The one place that bounds configuration numbers: finite, physical, and affordable.

Why: a value can type-check and still make no sense (a 1e-6 s time step gives 25
million steps an episode and a run that never ends; an infinite speed overflows).
Every number of every section is checked here, after its section's own checks:

* floats must be finite (NaN and +-inf are never a setting);
* a key in :data:`RANGES` (or a training budget in :data:`BUDGETS`) must lie in
  its closed range; any other number must
  lie within +-:data:`DEFAULT_MAX` (far beyond any sensible budget, so a typo
  such as ``rl_episodes=1e12`` is caught before it allocates or loops forever);
* the simulator's own relations (:func:`check_sim`): at most
  :data:`MAX_STEPS_PER_EPISODE` steps an episode, agents smaller than the scene.

The ranges are wide: every configuration the paper, CrowdNav or this project
uses lies well inside them.
"""

from __future__ import annotations

import math
from dataclasses import fields, is_dataclass
from typing import Any

from crowdplan.errors import CrowdplanError


class ConfigValueError(CrowdplanError):
    """A configuration value is out of range; the message names the key and the fix."""


def check(cond: bool, key: str, msg: str) -> None:
    """Raise a one-line :class:`ConfigValueError` naming ``key`` unless ``cond`` holds."""
    if not cond:
        raise ConfigValueError(f"{key}: {msg}")


def choice(value: str, key: str, options: tuple[str, ...]) -> None:
    """``value`` must be one of ``options``."""
    check(value in options, key, f"{value!r} is not one of {', '.join(options)}")


MAX_STEPS_PER_EPISODE = 10_000  # sim.time_limit_s / sim.time_step_s (the paper's episode: 100 steps)
MIN_TIME_STEP_S = 0.01  # below this, ORCA and the kinematics gain nothing and a run's cost explodes
MAX_TIME_STEP_S = 2.0  # above this, agents jump through each other between steps
MAX_SPEED_MPS = 10.0  # preferred speeds of robot and humans (people walk at ~1.4 m/s)
MAX_SCENE_M = 1_000.0  # circle radius, square width, noise and distances
MAX_RADIUS_M = 5.0  # an agent's radius
MAX_EPISODES = 10_000_000  # any episode count or interval (the paper trains 10,000)
MAX_LAYER_WIDTH = 4_096  # units in one hidden layer
MAX_LAYERS = 16
MAX_MEMORY = 2_000_000  # replay-memory capacity (preallocated; the paper's is 100,000)
DEFAULT_MAX = 1e9  # any number not listed in RANGES

RANGES: dict[str, tuple[float, float]] = {
    "seed": (0, 2**32 - 1),
    "sim.n_humans": (0, 500),
    "sim.time_step_s": (MIN_TIME_STEP_S, MAX_TIME_STEP_S),
    "sim.time_limit_s": (MIN_TIME_STEP_S, MAX_STEPS_PER_EPISODE * MAX_TIME_STEP_S),
    "sim.circle_radius_m": (0.0, MAX_SCENE_M),
    "sim.square_width_m": (0.0, MAX_SCENE_M),
    "sim.position_noise_m": (0.0, MAX_SCENE_M),
    "sim.human_radius_m": (0.0, MAX_RADIUS_M),
    "sim.robot_radius_m": (0.0, MAX_RADIUS_M),
    "sim.human_v_pref": (0.0, MAX_SPEED_MPS),
    "sim.robot_v_pref": (0.0, MAX_SPEED_MPS),
    "sim.discomfort_dist_m": (0.0, MAX_SCENE_M),
    "orca.neighbor_dist_m": (0.0, MAX_SCENE_M),
    "orca.max_neighbors": (1, 500),
    "orca.time_horizon_s": (0.0, 1_000.0),
    "orca.time_horizon_obst_s": (0.0, 1_000.0),
    "orca.radius_margin_m": (0.0, MAX_RADIUS_M),
    "orca.robot_safety_space_m": (0.0, MAX_RADIUS_M),
    "actions.n_headings": (1, 360),
    "actions.n_speeds": (1, 100),
    "eval.episodes": (1, 1_000_000),
}
# Training budgets: one bound for the DVL and A2CMP keys of the same name (dvl.X and a2cmp.X).
BUDGETS: dict[str, tuple[float, float]] = {
    "il_episodes": (0, MAX_EPISODES),
    "rl_episodes": (0, MAX_EPISODES),
    "il_epochs": (1, 100_000),
    "batch_size": (1, 1_000_000),
    "memory_capacity": (1, MAX_MEMORY),
    "validation_every": (1, MAX_EPISODES),
    "validation_cases": (0, 1_000_000),
    "checkpoint_every": (1, MAX_EPISODES),
    "il_lr": (0.0, 100.0),
    "rl_lr": (0.0, 100.0),
    "lr": (0.0, 100.0),
    "momentum": (0.0, 1.0),
    "ensemble": (1, 64),
    "batches_per_episode": (0, 100_000),
    "minibatches_per_episode": (0, 100_000),
    "target_update_episodes": (1, MAX_EPISODES),
    "sync_every_episodes": (1, MAX_EPISODES),
    "act_batch": (1, 1024),
    "epsilon_decay_episodes": (0, MAX_EPISODES),
}
BUDGET_SECTIONS = ("dvl", "a2cmp")


def value_range(key: str) -> tuple[float, float]:
    """The closed range a number under ``key`` (``section.name``) must lie in."""
    if key in RANGES:
        return RANGES[key]
    section, _, name = key.partition(".")
    if section in BUDGET_SECTIONS and name in BUDGETS:
        return BUDGETS[name]
    return (-DEFAULT_MAX, DEFAULT_MAX)


def _fail(key: str, msg: str) -> None:
    raise ConfigValueError(f"{key}: {msg}")


def _fmt(x: float) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def check_number(key: str, value: Any) -> None:
    """Raise a one-line :class:`ConfigValueError` unless ``value`` is finite and in the range of ``key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    if isinstance(value, float) and not math.isfinite(value):
        _fail(key, f"{value} is not a valid value; give a finite number")
    lo, hi = value_range(key)
    if not lo <= value <= hi:
        _fail(key, f"{_fmt(value)} is outside the supported range [{_fmt(lo)}, {_fmt(hi)}]")


def check_section(section: Any, name: str) -> None:
    """Check every number of a config section (tuples item by item) with :func:`check_number`."""
    for f in fields(section):
        value = getattr(section, f.name)
        key = f"{name}.{f.name}" if name else f.name
        if is_dataclass(value):
            continue
        if isinstance(value, tuple):
            if len(value) > MAX_LAYERS:
                _fail(key, f"{len(value)} entries; at most {MAX_LAYERS}")
            for item in value:
                check_number(key, item)
                if isinstance(item, int) and not isinstance(item, bool) and item > MAX_LAYER_WIDTH:
                    _fail(key, f"{item} units in one layer; at most {MAX_LAYER_WIDTH}")
        else:
            check_number(key, value)


def check_sim(sim: Any) -> None:
    """Relations between simulator numbers: a bounded episode and agents that fit the scene."""
    check_section(sim, "sim")
    steps = sim.time_limit_s / sim.time_step_s
    if steps > MAX_STEPS_PER_EPISODE + 1e-9:
        _fail(
            "sim.time_limit_s",
            f"{steps:.0f} steps an episode (time_limit_s / time_step_s); at most {MAX_STEPS_PER_EPISODE}: "
            "shorten the time limit or lengthen the time step",
        )
    for key in ("robot_radius_m", "human_radius_m"):
        if getattr(sim, key) >= sim.circle_radius_m:
            _fail(f"sim.{key}", f"must be smaller than sim.circle_radius_m ({_fmt(sim.circle_radius_m)} m)")


def check_relations(cfg: Any) -> None:
    """Settings that are each in range but cannot run together; called once the whole config exists."""
    if cfg.dvl.il_episodes < 1:
        _fail(
            "dvl.il_episodes",
            "DVL first learns V from ORCA demonstrations (Algorithm 1 line 1) and has no run without them; "
            "give at least 1 (A2CMP's ablation is a2cmp.imitation=false)",
        )
    a2 = cfg.a2cmp
    if a2.imitation and not a2.init_from and a2.il_episodes < 1:
        _fail(
            "a2cmp.il_episodes",
            "imitation needs at least 1 demonstration; give at least 1, or set a2cmp.imitation=false to skip it",
        )
