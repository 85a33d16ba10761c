"""The learning sections: deep V-learning (Algorithm 1) and A2CMP (Algorithm 3).

Split from config/schema.py (which re-exports both) to keep each module short; the same rules
hold: defaults are crowdplan's, a comment marks each departure from the paper, and the
``paper`` preset restores the paper's values.
"""

from __future__ import annotations

from dataclasses import dataclass

from crowdplan.config.limits import check as _check
from crowdplan.config.limits import choice as _choice


@dataclass(frozen=True)
class DVLConfig:
    """Deep V-learning (Algorithm 1; CrowdNav's CADRL training schedule)."""

    hidden_sizes: tuple[int, ...] = (150, 100, 100)
    value_net: str = "mlp"  # mlp: CADRL's MLP on all N humans | attention: SARL's attention pooling (issue 6)
    heading_feature: bool = True  # feed the robot's heading; CrowdNav zeroes it for holonomic robots
    ensemble: int = 3  # MLP value: the mean of K MLPs trained side by side; SARL: one; the paper: 1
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
    init_from: str = ""  # warm start: RL begins from this DVL/SARL run, checkpoint or shipped name; no imitation
    map_aware: bool = False  # act among obstacles: route subgoals, obstacle edges as entities, no heading (SARL)
    mixture: str = "none"  # none: this config's world | suite: each episode in a benchmark-suite cell, radii 0.3-0.5 m
    store_timeouts: bool = False  # also store timeouts, the last value bootstrapped; CrowdNav: goal or collision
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
        _choice(self.mirror, "dvl.mirror", ("off", "decide", "train"))
        _choice(self.mixture, "dvl.mixture", ("none", "suite"))
        _check(
            not self.map_aware or self.value_net == "attention",
            "dvl.map_aware",
            "obstacle edges join the crowd, which only SARL's attention value reads; set dvl.value_net=attention",
        )
        _check(
            not (self.map_aware and self.heading_feature),
            "dvl.map_aware",
            "MapAware hides the robot's heading but the lookahead's next states carry their candidates'; "
            "set dvl.heading_feature=false",
        )
        _check(
            self.mixture == "none" or self.map_aware,
            "dvl.mixture",
            "the suite's scenes have obstacles; set dvl.map_aware=true",
        )
        _check(
            self.mixture == "none" or bool(self.init_from),
            "dvl.mixture",
            "imitation runs in one world; train the mixture from a trained SARL with dvl.init_from=MODEL",
        )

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
    act_batch: int = 50  # RL episodes acted side by side by theta (never across a sync or checkpoint); 1: one by one
    entropy_coef: float = 0.0  # beta; Table 2: 0.01, which flattens pi over DVL's near-ties (docs/paper-choices.md)
    critic_coef: float = 0.5  # lambda
    encoder: str = "mlp"  # mlp: Table 1 | attention: SARL-style pooling over humans, any crowd size (issue 6)
    frame: str = "robot_centric"  # robot_centric | world: input normalisation (docs/paper-choices.md)
    policy_loss: str = "ratio"  # ratio: -min(pi/mu, clip) A, bounded on replayed data | log: Eq. 25 literally
    ratio_clip: float = 2.0  # truncation of pi/mu in the ratio loss
    normalize_advantage: bool = True  # standardise A per minibatch (common A2C practice, not in the paper)
    store_timeouts: bool = False  # also store timeouts, the last value bootstrapped; the paper: goal or collision
    map_aware: bool = False  # act among obstacles: route subgoals, obstacle edges as entities, no heading (attention)
    mixture: str = "none"  # none: this config's world | suite: each episode in a benchmark-suite cell, radii 0.3-0.5 m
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
        _choice(self.mixture, "a2cmp.mixture", ("none", "suite"))
        _check(
            not self.map_aware or self.encoder == "attention",
            "a2cmp.map_aware",
            "obstacle edges join the crowd, which only the attention encoder reads; set a2cmp.encoder=attention",
        )
        _check(
            self.mixture == "none" or self.map_aware,
            "a2cmp.mixture",
            "the suite's scenes have obstacles; set a2cmp.map_aware=true",
        )
        _check(
            self.mixture == "none" or bool(self.init_from) or not self.imitation,
            "a2cmp.mixture",
            "imitation runs in one world; train the mixture from a2cmp.init_from=MODEL or with a2cmp.imitation=false",
        )
        _check(self.ratio_clip > 0, "a2cmp.ratio_clip", "must be positive")
        _check(0.0 <= self.td_lambda <= 1.0, "a2cmp.td_lambda", "must lie in [0, 1]")
        _check(self.il_regret_coef >= 0, "a2cmp.il_regret_coef", "must be non-negative")
        for key in (
            "il_epochs",
            "batch_size",
            "memory_capacity",
            "sync_every_episodes",
            "act_batch",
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
