"""Configuration sections, with crowdplan's defaults.

Most defaults are the paper's settings, or CrowdNav's where the paper is silent; where a
default departs from what the paper writes, its comment says so, and the ``paper`` preset
(``--config paper``, ``configs/paper.toml``) restores the paper's value. Every key is listed
in docs/config.md. Every section validates itself at construction (``__post_init__``), so an
object that exists is a valid one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, is_dataclass

# ConfigValueError lives beside the bounds it reports; imported from here as before.
from crowdplan.config.limits import ConfigValueError, check_relations, check_section, check_sim
from crowdplan.config.limits import check as _check
from crowdplan.config.limits import choice as _choice
from crowdplan.config.training import A2CMPConfig, DVLConfig
from crowdplan.config.world import WorldConfig

__all__ = ["A2CMPConfig", "Config", "ConfigValueError", "DVLConfig", "WorldConfig"]


@dataclass(frozen=True)
class SimConfig:
    """World and scenario (paper §II, §IV.B-C; CrowdNav defaults where the paper is silent)."""

    scenario: str = "circle_crossing"  # circle_crossing | square_crossing
    n_humans: int = 5  # number of humans N
    time_step_s: float = 0.25  # control and simulation period
    time_limit_s: float = 25.0  # episode ends (truncated) at this time
    circle_radius_m: float = 4.0  # circle crossing: 8 m wide circle at the origin
    square_width_m: float = 10.0  # square crossing: side of the square
    position_noise_m: float = 0.5  # circle crossing: U(-noise, noise) added to each start axis
    human_radius_m: float = 0.3
    human_v_pref: float = 1.0
    randomize_human_radius: bool = False  # one radius ~ U(0.3, 0.5) per episode for all humans (§IV.B)
    robot_radius_m: float = 0.3
    robot_v_pref: float = 1.0
    robot_visible: bool = True  # humans see and avoid the robot (the paper's setting)
    human_policy: str = "orca"  # orca | constant_velocity
    kinematics: str = "holonomic"  # holonomic: any velocity | unicycle: moves along its heading, bounded turn
    max_turn_rad: float = math.pi / 4  # unicycle: largest heading change per time step (CrowdNav's rotation limit)
    discomfort_dist_m: float = 0.2  # separation below this is discomfort
    train_positions: str = "circle"  # training episodes: circle: starts on the circle | disc: goals in it (§IV.B)

    def __post_init__(self) -> None:
        _choice(self.scenario, "sim.scenario", ("circle_crossing", "square_crossing"))
        _choice(self.human_policy, "sim.human_policy", ("orca", "constant_velocity"))
        _choice(self.kinematics, "sim.kinematics", ("holonomic", "unicycle"))
        _choice(self.train_positions, "sim.train_positions", ("circle", "disc"))
        _check(
            self.train_positions == "circle" or self.scenario == "circle_crossing",
            "sim.train_positions",
            '"disc" is a circle-crossing distribution; set sim.scenario = "circle_crossing"',
        )
        _check(0 < self.max_turn_rad <= math.pi, "sim.max_turn_rad", "must lie in (0, pi]")
        _check(0 <= self.n_humans <= 500, "sim.n_humans", "must be between 0 and 500")
        _check(self.time_step_s > 0, "sim.time_step_s", "must be positive")
        _check(self.time_limit_s >= self.time_step_s, "sim.time_limit_s", "must be at least one time step")
        for key in ("circle_radius_m", "square_width_m", "human_radius_m", "robot_radius_m"):
            _check(getattr(self, key) > 0, f"sim.{key}", "must be positive")
        for key in ("human_v_pref", "robot_v_pref"):
            _check(getattr(self, key) > 0, f"sim.{key}", "must be positive")
        _check(self.position_noise_m >= 0, "sim.position_noise_m", "must be non-negative")
        _check(self.discomfort_dist_m >= 0, "sim.discomfort_dist_m", "must be non-negative")
        check_sim(self)  # finite, physical, bounded cost (config/limits.py)

    @property
    def turn_limit(self) -> float | None:
        """Largest heading change per step, or None for a holonomic robot."""
        return self.max_turn_rad if self.kinematics == "unicycle" else None

    @property
    def max_steps(self) -> int:
        """Number of steps before the time limit (25 s / 0.25 s = 100)."""
        return int(math.floor(self.time_limit_s / self.time_step_s + 1e-9))


@dataclass(frozen=True)
class OrcaConfig:
    """ORCA parameters shared by ORCA humans and the ORCA robot (CrowdNav's values)."""

    neighbor_dist_m: float = 10.0
    max_neighbors: int = 10
    time_horizon_s: float = 5.0
    time_horizon_obst_s: float = 5.0
    radius_margin_m: float = 0.01  # added to every agent radius inside ORCA
    robot_safety_space_m: float = 0.0  # extra radius the ORCA robot policy keeps (CrowdNav demos: 0.15)

    def __post_init__(self) -> None:
        _check(self.neighbor_dist_m > 0, "orca.neighbor_dist_m", "must be positive")
        _check(self.max_neighbors >= 1, "orca.max_neighbors", "must be at least 1")
        _check(self.time_horizon_s > 0, "orca.time_horizon_s", "must be positive")
        _check(self.time_horizon_obst_s > 0, "orca.time_horizon_obst_s", "must be positive")
        _check(self.radius_margin_m >= 0, "orca.radius_margin_m", "must be non-negative")
        _check(self.robot_safety_space_m >= 0, "orca.robot_safety_space_m", "must be non-negative")


@dataclass(frozen=True)
class RewardConfig:
    """Paper Eq. 20, each term configurable. See docs/paper-choices.md for the discomfort form."""

    collision: float = -0.25
    success: float = 1.0
    timeout: float = 0.0
    discomfort_form: str = "crowdnav"  # crowdnav: (d - 0.2) * 0.5 * dt ; cadrl: -0.1 + d/2 ; none
    discount: float = 0.9  # gamma, applied as gamma ** (dt * v_pref) per step
    shaping: str = "none"  # none (the paper) | progress: + gamma_step Phi(s') - Phi(s), Phi = -coef * goal distance
    shaping_coef: float = 0.1  # progress shaping: reward per metre to the goal

    def __post_init__(self) -> None:
        _choice(self.discomfort_form, "reward.discomfort_form", ("cadrl", "crowdnav", "none"))
        _choice(self.shaping, "reward.shaping", ("none", "progress"))
        _check(
            math.isfinite(self.shaping_coef) and self.shaping_coef >= 0, "reward.shaping_coef", "must be finite, >= 0"
        )
        _check(0.0 < self.discount <= 1.0, "reward.discount", "must lie in (0, 1]")
        for key in ("collision", "success", "timeout"):
            _check(math.isfinite(getattr(self, key)), f"reward.{key}", "must be finite")


@dataclass(frozen=True)
class ActionConfig:
    """The discrete action set: headings x speeds + stop (paper §IV.A: 16 x 5 + 1 = 81)."""

    n_headings: int = 16
    n_speeds: int = 5
    speed_spacing: str = "linear"  # linear: i/5 v_pref (paper) ; exponential: CrowdNav's

    def __post_init__(self) -> None:
        _check(self.n_headings >= 1, "actions.n_headings", "must be at least 1")
        _check(self.n_speeds >= 1, "actions.n_speeds", "must be at least 1")
        _choice(self.speed_spacing, "actions.speed_spacing", ("linear", "exponential"))


@dataclass(frozen=True)
class EvalConfig:
    """Evaluation protocol (§IV.C)."""

    episodes: int = 500
    phase: str = "test"  # test | val | train

    def __post_init__(self) -> None:
        _check(self.episodes >= 1, "eval.episodes", "must be at least 1")
        _choice(self.phase, "eval.phase", ("test", "val", "train"))
        check_section(self, "eval")


@dataclass(frozen=True)
class Config:
    """Everything a run needs; saved with every run."""

    sim: SimConfig = field(default_factory=SimConfig)
    orca: OrcaConfig = field(default_factory=OrcaConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    actions: ActionConfig = field(default_factory=ActionConfig)
    dvl: DVLConfig = field(default_factory=DVLConfig)
    a2cmp: A2CMPConfig = field(default_factory=A2CMPConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    world: WorldConfig = field(default_factory=WorldConfig)  # obstacles, scenes, human models (config/world.py)
    seed: int = 0  # training seed

    def __post_init__(self) -> None:
        _check(self.seed >= 0, "seed", "must be non-negative")
        # Every number of every section, also for sections built directly in Python (config/limits.py).
        check_section(self, "")
        for f in fields(self):
            section = getattr(self, f.name)
            # sim checks itself (check_sim); world bounds its nested obstacle lists itself (config/world.py)
            if f.name not in ("sim", "world") and is_dataclass(section):
                check_section(section, f.name)
        check_relations(self)


SECTIONS = {f.name: f for f in fields(Config)}
