"""A safety shield: the learned policy's most probable action that does not collide soon.

Why: a learned local planner leaves a few percent of its episodes in collisions it
could have seen coming, with a wall it knows exactly or with a human walking
straight at it. A robot's safety layer vetoes such commands. The shield checks
every action of the policy's set as the world checks a step (closest approach,
:mod:`crowdplan.sim.geometry`; the swept path against every obstacle edge,
:mod:`crowdplan.sim.obstacles`), with each human assumed to keep its observed
velocity: against walls over the next step (the robot can stop at the next
decision), against humans over :data:`HORIZON_STEPS` steps of the action held (a
human faster than the robot, or crossing its path, cannot be dodged in the step
after it is one step away). It changes a decision only when the policy's own
choice would collide under that prediction; it then takes the best-ranked action
that would not (A2CMP's most probable, a DVL's or SARL's highest valued), over
the longest horizon for which one exists. If every action would collide even
within one step, it keeps clear of the walls, which are
certain, and takes the largest gap to the humans among the actions that do (the
largest gap of all if none does). Humans who turn can still collide: it is a
filter, not a guarantee. The horizon's measurements are in docs/world.md.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from crowdplan import types as T
from crowdplan.errors import CrowdplanError
from crowdplan.policies.a2cmp import A2CMPPolicy
from crowdplan.policies.base import Observation, Policy, PolicyOutput
from crowdplan.policies.dvl import DVLPolicy
from crowdplan.sim.geometry import min_separation
from crowdplan.sim.obstacles import segments_of, sweep_distance

HORIZON_STEPS = 4  # 1 s at the paper's 0.25 s step: long enough to step out of a human's path (docs/world.md)


class Shielded:
    """Wraps a policy with a discrete action set whose output ranks its actions (``action_probs``, or a DVL's
    ``action_values``) and carries ``action_frame_rad``: A2CMP, DVL and SARL models, and
    :class:`~crowdplan.policies.map_aware.MapAware` over them."""

    def __init__(self, inner: Policy, horizon_steps: int = HORIZON_STEPS) -> None:
        if horizon_steps < 1:
            raise CrowdplanError(f"the shield's horizon is at least one step, got {horizon_steps}")
        self.horizon_steps = int(horizon_steps)
        base = inner
        while not isinstance(base, A2CMPPolicy | DVLPolicy) and hasattr(base, "inner"):
            base = base.inner
        if not isinstance(base, A2CMPPolicy | DVLPolicy):
            raise CrowdplanError(
                f"--shield needs a policy that ranks its actions (a2cmp, a2cmp_attention, a2cmp_robust, dvl, "
                f"sarl); {inner.name!r} does not"
            )
        self.inner = inner
        self.name = inner.name

    def __getattr__(self, item: str):  # actions, crowd_size_free, checkpoint_meta, ... of the inner policy
        if item == "inner":
            raise AttributeError(item)
        return getattr(self.inner, item)

    def gaps_apart(self, obs: Observation, velocities: np.ndarray, steps: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """The gaps (B, K) to the nearest human over the next ``steps`` steps and to the nearest obstacle
        edge over the next step of candidate velocities (B, K, 2), apart (inf: none)."""
        return self.human_gaps(obs, velocities, steps), self.wall_gaps(obs, velocities)

    def human_gaps(self, obs: Observation, velocities: np.ndarray, steps: int) -> np.ndarray:
        """The gaps (B, K) to the nearest human over the next ``steps`` steps (inf: none)."""
        robot, humans = obs.robot, obs.humans
        b, k = velocities.shape[:2]
        if not humans.shape[1]:
            return np.full((b, k), np.inf)
        real = humans[..., T.H_RADIUS] >= 0  # padding rows (radius -1) are no one
        sep = min_separation(
            np.broadcast_to(robot[:, None, T.R_PX : T.R_PY + 1], (b, k, 2)),
            velocities,
            np.broadcast_to(robot[:, None, T.R_RADIUS], (b, k)),
            humans[:, None, :, T.H_PX : T.H_PY + 1],
            humans[:, None, :, T.H_VX : T.H_VY + 1],
            humans[:, None, :, T.H_RADIUS],
            obs.time_step_s * steps,
        )
        return np.where(real[:, None, :], sep, np.inf).min(axis=2)

    def wall_gaps(self, obs: Observation, velocities: np.ndarray) -> np.ndarray:
        """The gaps (B, K) to the nearest obstacle edge over the next step (inf: none): walls stand still,
        so one step is enough (the robot can stop at the next decision)."""
        robot, dt = obs.robot, obs.time_step_s
        wall = np.full(velocities.shape[:2], np.inf)
        for i, shapes in enumerate(obs.obstacle_shapes or ()):
            if shapes:
                pos = np.broadcast_to(robot[i, T.R_PX : T.R_PY + 1], velocities.shape[1:])
                swept = sweep_distance(pos, pos + velocities[i] * dt, segments_of(shapes))
                wall[i] = swept.min(axis=1) - robot[i, T.R_RADIUS]
        return wall

    def _velocities(self, obs: Observation, index: np.ndarray, frame: np.ndarray) -> np.ndarray:
        """World velocities (B, K, 2) of action indices (B, K), each row in its own action frame."""
        b, k = index.shape
        v_pref = np.broadcast_to(obs.robot[:, None, T.R_VPREF], (b, k))
        angle = np.broadcast_to(frame.reshape(b, 1), (b, k))
        return self.actions.world_velocity(index.ravel(), v_pref.ravel(), angle.ravel()).reshape(b, k, 2)

    def act(self, obs: Observation, rng: np.random.Generator) -> PolicyOutput:
        out = self.inner.act(obs, rng)
        rank = out.extras["action_probs"] if "action_probs" in out.extras else out.extras["action_values"]
        frame = np.asarray(out.extras["action_frame_rad"], dtype=float).reshape(-1)
        chosen = out.action_index
        h = self.horizon_steps
        # The policy's own choice first: most decisions keep it, and then no other action is scored.
        human, wall = self.gaps_apart(obs, self._velocities(obs, chosen[:, None], frame), h)
        unsafe = np.minimum(human, wall)[:, 0] < 0.0
        if not unsafe.any():
            return dataclasses.replace(out, extras={**out.extras, "shielded": unsafe})
        rows = np.flatnonzero(unsafe)
        sub = obs.select(rows)
        every = np.broadcast_to(np.arange(rank.shape[1]), (len(rows), rank.shape[1]))
        candidates = self._velocities(sub, every, frame[rows])
        wall = self.wall_gaps(sub, candidates)  # the same for every horizon
        best = np.full(len(rows), -1)
        for steps in range(h, 0, -1):  # the longest horizon over which some action is safe
            human = self.human_gaps(sub, candidates, steps)
            safe = (human >= 0.0) & (wall >= 0.0)
            pick = safe.any(axis=1) & (best < 0)
            best = np.where(pick, np.argmax(np.where(safe, rank[rows], -np.inf), axis=1), best)
            if (best >= 0).all():
                break  # every row has its action: no fallback needs the shorter horizons
        # Where no action is safe, walls come first (they are certain; a predicted human may turn
        # away): the largest human gap among the actions that clear every wall, else the largest gap.
        clear = wall >= 0.0
        fallback = np.where(clear.any(axis=1, keepdims=True), np.where(clear, human, -np.inf), np.minimum(human, wall))
        best = np.where(best >= 0, best, np.argmax(fallback, axis=1))
        index, vel = chosen.copy(), np.array(out.velocities, dtype=float, copy=True)
        index[rows] = best
        vel[rows] = candidates[np.arange(len(rows)), best]
        return dataclasses.replace(out, velocities=vel, action_index=index, extras={**out.extras, "shielded": unsafe})
