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
from crowdplan.config.world import WorldConfig


def _check(cond: bool, key: str, msg: str) -> None:
    if not cond:
        raise ConfigValueError(f"{key}: {msg}")


def _choice(value: str, key: str, options: tuple[str, ...]) -> None:
    _check(value in options, key, f"{value!r} is not one of {', '.join(options)}")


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
    shaping_coef: float = 0.1  # progress shaping: potential per metre to the goal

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
class DVLConfig:
    """Deep V-learning (Algorithm 1; CrowdNav's CADRL training schedule)."""

    hidden_sizes: tuple[int, ...] = (150, 100, 100)
    value_net: str = "mlp"  # mlp: CADRL's MLP on all N humans | attention: SARL's attention pooling (issue 6)
    heading_feature: bool = True  # feed the robot's heading; CrowdNav zeroes it for holonomic robots
    ensemble: int = 3  # MLP value: the mean of K MLPs trained side by side; SARL: one; the paper: 1
    member_threads: int = 1  # threads that compute the ensemble's members side by side; same numbers
    slot_order: str = "decision"  # decision: one human-to-slot map for all candidates | candidate: each its own
    action_frame: str = "world"  # goal: headings laid out from the goal direction | world: from the x axis
    il_episodes: int = 3000
    il_epochs: int = 50
    il_lr: float = 0.01
    il_safety_space_m: float = 0.15  # ORCA demonstrator's safety space
    rl_episodes: int = 10000
    rl_lr: float = 0.001
    momentum: float = 0.9  # SGD momentum (CrowdNav's); the paper gives only the rate
    batch_size: int = 100
    batches_per_episode: int = 100
    memory_capacity: int = 100000
    target_update_episodes: int = 50
    epsilon_start: float = 0.5
    epsilon_end: float = 0.1
    epsilon_decay_episodes: int = 4000
    validation_every: int = 1000
    validation_cases: int = 100
    checkpoint_every: int = 500
    # V(s) averaged with V(mirror s): off | decide (validated, kept and evaluated decisions) |
    # train (also acting in training and TD targets, plus mirrored minibatch rows)
    mirror: str = "train"

    def __post_init__(self) -> None:
        _check(
            len(self.hidden_sizes) >= 1 and all(h > 0 for h in self.hidden_sizes),
            "dvl.hidden_sizes",
            "needs positive sizes",
        )
        for key in (
            "il_epochs",
            "batch_size",
            "memory_capacity",
            "target_update_episodes",
            "validation_every",
            "checkpoint_every",
        ):
            _check(getattr(self, key) >= 1, f"dvl.{key}", "must be at least 1")
        for key in ("il_episodes", "rl_episodes", "batches_per_episode", "validation_cases", "epsilon_decay_episodes"):
            _check(getattr(self, key) >= 0, f"dvl.{key}", "must be non-negative")
        _check(
            0 <= self.epsilon_end <= 1 and 0 <= self.epsilon_start <= 1, "dvl.epsilon_start", "epsilons lie in [0, 1]"
        )
        _check(self.il_lr > 0 and self.rl_lr > 0, "dvl.rl_lr", "learning rates must be positive")
        _choice(self.action_frame, "dvl.action_frame", ("world", "goal"))
        _choice(self.value_net, "dvl.value_net", ("mlp", "attention"))
        _choice(self.slot_order, "dvl.slot_order", ("decision", "candidate"))
        _check(self.ensemble >= 1, "dvl.ensemble", "must be at least 1")
        _check(self.member_threads >= 1, "dvl.member_threads", "must be at least 1")
        _choice(self.mirror, "dvl.mirror", ("off", "decide", "train"))

    @property
    def mirrored_decisions(self) -> bool:
        """Whether the validated, kept and evaluated policy mirror-averages V."""
        return self.mirror != "off"

    @property
    def mirrored_training(self) -> bool:
        """Whether acting in training, the TD targets and the minibatch rows use the mirror too."""
        return self.mirror == "train"


@dataclass(frozen=True)
class A2CMPConfig:
    """A2CMP (Algorithm 3, Tables 1 and 2)."""

    hidden_sizes: tuple[int, int] = (128, 256)  # Table 1: Linear 1 and Linear 2 outputs
    il_episodes: int = 3000  # |D|, demonstrations by the trained DVL
    il_epochs: int = 50
    il_lr: float = 0.01  # imitation: SGD with momentum 0.9, like CrowdNav's
    il_regret_coef: float = 200.0  # k: adds k E_pi[max Q - Q(a)] of the DVL teacher to imitation; 0: labels only
    imitation: bool = True  # False gives the ablation "A2CMP without IL"
    init_from: str = ""  # warm start: RL begins from this A2CMP run/checkpoint's weights, no demonstrations
    rl_episodes: int = 10000  # M
    lr: float = 0.0001  # Table 2: 0.001; with Adam that drifts the greedy policy (docs/paper-choices.md)
    rl_optimizer: str = "adam"  # adam | sgd (momentum 0.9), for reinforcement learning; the paper gives only the rate
    batch_size: int = 100  # L
    minibatches_per_episode: int = 1  # N
    td_lambda: float = 1.0  # 1: Monte-Carlo return of the stored episode; 0: Eq. 19's one-step target
    update_per: str = "minibatch"  # experience: one step per sampled experience (Alg. 3 lines 17-25) | minibatch
    memory_capacity: int = 100000
    sync_every_episodes: int = 50  # K: behaviour <- learner
    entropy_coef: float = 0.0  # beta; Table 2: 0.01, which flattens pi over DVL's near-ties (docs/paper-choices.md)
    critic_coef: float = 0.5  # lambda
    encoder: str = "mlp"  # mlp: Table 1 | attention: SARL-style pooling over humans, any crowd size (issue 6)
    frame: str = "robot_centric"  # robot_centric | world: input normalisation (docs/paper-choices.md)
    policy_loss: str = "ratio"  # ratio: -min(pi/mu, clip) A, bounded on replayed data | log: Eq. 25 literally
    ratio_clip: float = 2.0  # truncation of pi/mu in the ratio loss
    normalize_advantage: bool = True  # standardise A per minibatch (common A2C practice, not in the paper)
    validation_every: int = 1000
    validation_cases: int = 100
    checkpoint_every: int = 500

    def __post_init__(self) -> None:
        _check(
            len(self.hidden_sizes) == 2 and all(h > 0 for h in self.hidden_sizes),
            "a2cmp.hidden_sizes",
            "needs two positive sizes",
        )
        _choice(self.frame, "a2cmp.frame", ("robot_centric", "world"))
        _choice(self.rl_optimizer, "a2cmp.rl_optimizer", ("adam", "sgd"))
        _choice(self.policy_loss, "a2cmp.policy_loss", ("ratio", "log"))
        _choice(self.update_per, "a2cmp.update_per", ("minibatch", "experience"))
        _choice(self.encoder, "a2cmp.encoder", ("mlp", "attention"))
        _check(
            self.encoder == "mlp" or self.frame == "robot_centric",
            "a2cmp.encoder",
            "the attention encoder reads the robot-centred joint state; set a2cmp.frame=robot_centric",
        )
        _check(self.ratio_clip > 0, "a2cmp.ratio_clip", "must be positive")
        _check(0.0 <= self.td_lambda <= 1.0, "a2cmp.td_lambda", "must lie in [0, 1]")
        _check(self.il_regret_coef >= 0, "a2cmp.il_regret_coef", "must be non-negative")
        for key in (
            "il_epochs",
            "batch_size",
            "memory_capacity",
            "sync_every_episodes",
            "validation_every",
            "checkpoint_every",
        ):
            _check(getattr(self, key) >= 1, f"a2cmp.{key}", "must be at least 1")
        for key in ("il_episodes", "rl_episodes", "minibatches_per_episode", "validation_cases"):
            _check(getattr(self, key) >= 0, f"a2cmp.{key}", "must be non-negative")
        _check(self.lr > 0 and self.il_lr > 0, "a2cmp.lr", "learning rates must be positive")
        _check(
            self.entropy_coef >= 0 and self.critic_coef >= 0, "a2cmp.entropy_coef", "coefficients must be non-negative"
        )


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
