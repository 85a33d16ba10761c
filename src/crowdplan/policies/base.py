"""The small protocols of policies and their networks: what callers may rely on, without probing."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from crowdplan import types as T


@dataclass(frozen=True)
class Observation:
    """What the robot observes in each of B episodes.

    Attributes:
        robot: robot full states (B, 9), layout :data:`crowdplan.types.ROBOT_FIELDS`.
        humans: human observable states (B, N, 5), layout :data:`crowdplan.types.HUMAN_FIELDS`.
        time_step_s: control period, needed by lookahead models.
        max_turn_rad: a unicycle robot's largest heading change per step; None if holonomic.
        obstacles: in scenes with static obstacles, the robot's nearest obstacle edges as static
            entities (B, K, 5) in the human layout, zero rows past each scene's edges
            (:meth:`crowdplan.sim.CrowdState.obstacle_entities`, docs/world.md); None in open scenes.
            :class:`~crowdplan.policies.map_aware.MapAware` hands them to a learned policy.
        obstacle_shapes: in scenes with static obstacles, each episode's whole static map: its
            obstacles as ``(V, 2)`` vertex arrays (two vertices a segment, more a counter-clockwise
            polygon), as the scene drew them; None in open scenes. A robot is assumed to know the
            map; the ORCA robot plans its route on it and hands it to RVO2 (docs/world.md).
        obstacle_mask: (B, K), 1 where a row of ``obstacles`` is a real edge; None with ``obstacles``.
    """

    robot: np.ndarray
    humans: np.ndarray
    time_step_s: float
    max_turn_rad: float | None = None
    obstacles: np.ndarray | None = None
    obstacle_shapes: tuple[tuple[np.ndarray, ...], ...] | None = None
    obstacle_mask: np.ndarray | None = None

    @property
    def batch_size(self) -> int:
        return self.robot.shape[0]

    def select(self, rows: np.ndarray) -> Observation:
        obstacles = None if self.obstacles is None else self.obstacles[rows]
        mask = None if self.obstacle_mask is None else self.obstacle_mask[rows]
        shapes = None
        if self.obstacle_shapes is not None:  # index like the arrays (integer rows or a boolean mask)
            shapes = tuple(self.obstacle_shapes[i] for i in np.arange(self.batch_size)[rows].tolist())
        return Observation(
            self.robot[rows], self.humans[rows], self.time_step_s, self.max_turn_rad, obstacles, shapes, mask
        )


@dataclass
class PolicyOutput:
    """Velocities (B, 2); discrete action indices (B,) or -1 where the action is continuous; extras."""

    velocities: np.ndarray
    action_index: np.ndarray
    extras: dict[str, np.ndarray] = field(default_factory=dict)


def check_crowd_size(obs: Observation, expected: int, policy: str, nearest: bool = False) -> None:
    """Fixed-input networks see exactly the number of humans they were trained with.

    With ``nearest`` a larger crowd is allowed: the network then reads its nearest ``expected``.
    """
    n = obs.humans.shape[1]
    if n != expected and not (nearest and n > expected):
        from crowdplan.errors import CrowdplanError

        hint = "" if n < expected else ", or pass --nearest-n to feed it the nearest humans"
        raise CrowdplanError(
            f"this {policy} model was trained with {expected} humans but the scene has {n}; "
            f"evaluate with --humans {expected}{hint}, or train a model for this crowd size"
        )


def nearest_humans(obs: Observation, n: int) -> Observation:
    """The same observation with only each robot's ``n`` nearest humans (nearest first)."""
    from crowdplan.policies.features import nearest_first

    if obs.humans.shape[1] <= n:
        return obs
    order = nearest_first(obs.robot, obs.humans)[:, :n]
    humans = np.take_along_axis(obs.humans, order[..., None], axis=1)
    return dataclasses.replace(obs, humans=humans)


DUMMY_DISTANCE_M = 10.0  # a fixed-input network's missing human stands at least this far behind the robot
DUMMY_RADIUS_M = 0.3  # and has a human's radius


def has_absent(obs: Observation) -> bool:
    """Whether some human row is no one (radius < 0: absent from a replayed scene, or padding)."""
    return bool(obs.humans.size) and bool((obs.humans[..., T.H_RADIUS] < 0).any())


def present_first(obs: Observation, width: int = 0, dummies: bool = False) -> Observation:
    """Each robot's present humans, nearest first, padded to the most any robot sees (at least ``width``).

    A replayed scene's crowd comes and goes (docs/world.md), and absent humans are
    rows of negative radius. Networks that pool the crowd ignore such rows, so they
    pad the rest (``dummies=False``). A fixed-input network has a slot for each of
    its humans whether or not anyone is there; with ``dummies`` an empty slot is a
    standing human of :data:`DUMMY_RADIUS_M` far behind the robot, away from its
    goal (at least :data:`DUMMY_DISTANCE_M` and a metre beyond anyone present, so
    that it sorts last), where CrowdNav++'s dummy humans of a partly seen crowd
    also stand.
    """
    from crowdplan.policies.features import nearest_first

    humans, robot = obs.humans, obs.robot
    here = humans[..., T.H_RADIUS] >= 0
    count = here.sum(axis=1)
    w = max(int(width), int(count.max(initial=0)))
    order = nearest_first(robot, np.where(here[..., None], humans, np.inf))  # absent rows sort last
    out = np.take_along_axis(humans, order[..., None], axis=1)
    if out.shape[1] < w:
        out = np.concatenate([out, np.zeros((out.shape[0], w - out.shape[1], T.HUMAN_DIM))], axis=1)
    out = out[:, :w].copy()
    empty = np.arange(w)[None, :] >= count[:, None]
    pos = robot[:, T.R_PX : T.R_PY + 1]
    away = pos - robot[:, T.R_GX : T.R_GY + 1]
    norm = np.hypot(away[:, 0], away[:, 1])
    away = np.where(norm[:, None] > 1e-9, away / np.maximum(norm, 1e-12)[:, None], [0.0, -1.0])
    dist = np.hypot(*(np.where(here[..., None], humans[..., :2], pos[:, None]) - pos[:, None]).transpose(2, 0, 1))
    far = np.maximum(DUMMY_DISTANCE_M, dist.max(axis=1, initial=0.0) + DUMMY_RADIUS_M + 1.0)
    fill = np.zeros((out.shape[0], T.HUMAN_DIM))
    fill[:, T.H_PX : T.H_PY + 1] = pos + away * far[:, None]
    fill[:, T.H_RADIUS] = DUMMY_RADIUS_M if dummies else T.ABSENT_RADIUS
    out = np.where(empty[..., None], fill[:, None, :], out)
    return dataclasses.replace(obs, humans=out)


@runtime_checkable
class Policy(Protocol):
    """A robot policy. ``rng`` is the only source of randomness it may use."""

    name: str

    def act(self, obs: Observation, rng: np.random.Generator) -> PolicyOutput: ...


@runtime_checkable
class ActionValuePolicy(Policy, Protocol):
    """A value-based policy (DVL): scores every discrete action, in an action frame it can change.

    A2CMP's imitation needs both: the teacher acts over the actor's labels (``in_frame``)
    and its action values weight the regret term.
    """

    def action_values(self, obs: Observation) -> np.ndarray:
        """R(s, a) + gamma V(s'_a) for every action: (B, K)."""
        ...

    def in_frame(self, action_frame: str) -> ActionValuePolicy:
        """The same policy with its headings laid out from ``world`` or the ``goal`` direction."""
        ...

    def index_velocity(self, index: np.ndarray, robot: np.ndarray) -> np.ndarray:
        """World-frame velocities (B, 2) of action indices (B,) in this policy's action frame."""
        ...


@runtime_checkable
class ValueNet(Protocol):
    """DVL's state-value network V(s) (numpy, hand-written gradients): MLP, ensemble or SARL's attention.

    Attributes:
        input_dim: value features it reads, or None when it reads any crowd size.
        hidden_sizes: the value MLP's hidden layers.
        crowd_size_free: True when one set of weights serves any number of humans.
        members: K networks averaged (an ensemble); 1 otherwise.
    """

    input_dim: int | None
    hidden_sizes: tuple[int, ...]
    crowd_size_free: bool
    members: int

    def __call__(self, x: np.ndarray) -> np.ndarray: ...

    def member_values(self, x: np.ndarray) -> np.ndarray:
        """Each member's value (K, ...); member k reads row k of per-member inputs (K, B, d)."""
        ...

    def architecture(self) -> dict | None:
        """What a checkpoint needs beyond ``hidden_sizes`` to rebuild the network (None: nothing)."""
        ...

    def sgd_mse_step(self, x: np.ndarray, target: np.ndarray, lr: float, momentum: float) -> float: ...

    def parameters(self) -> list[np.ndarray]: ...

    def state_dict(self) -> dict[str, np.ndarray]: ...

    def load_state_dict(self, state: dict[str, np.ndarray], optimizer: dict[str, np.ndarray] | None = None) -> None: ...

    def optimizer_state(self) -> dict[str, np.ndarray]: ...

    def reset_optimizer(self) -> None: ...

    def copy_from(self, other: ValueNet) -> None: ...
