"""Deep V-learning's robot policy: one-step lookahead on a learned state value (paper Eq. 10).

a_t = argmax_a R(s, a) + gamma^(dt v_pref) V(s'_a). The next state s'_a comes
from an explicit transition model: the robot moves by a and the humans keep
their observed velocities (constant velocity). The policy never touches the
simulator, so it uses no privileged look at the humans' true next states
(CrowdNav's ``query_env`` does). R is :mod:`crowdplan.envs.rewards`.
"""

from __future__ import annotations

import copy

import numpy as np

from crowdplan import types as T
from crowdplan.config import RewardConfig, SimConfig
from crowdplan.envs.actions import ActionSet
from crowdplan.envs.rewards import goal_distance, reward_terms, step_discount, total_reward
from crowdplan.errors import CrowdplanError
from crowdplan.policies.attention_value import AttentionValue
from crowdplan.policies.base import Observation, PolicyOutput, ValueNet, check_crowd_size, has_absent, present_first
from crowdplan.policies.features import (
    HUMAN_FEATURES,
    SELF_FEATURES,
    goal_angle,
    mirror_features,
    nearest_first,
    value_features,
)
from crowdplan.sim.geometry import min_separation, rotate_vectors


def lookahead(
    robot: np.ndarray, humans: np.ndarray, unit_velocities: np.ndarray, time_step_s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Constant-velocity transition model for every candidate action.

    Args:
        robot: (B, 9) robot full states; humans: (B, N, 5); unit_velocities: (K, 2) or, per
            state, (B, K, 2), for v_pref = 1.

    Returns:
        next robot states (B, K, 9), next humans (B, N, 5) (the same for every action),
        minimum separation over the step (B, K) and goal reached (B, K).
    """
    uv = unit_velocities if unit_velocities.ndim == 3 else unit_velocities[None]
    b, k = robot.shape[0], uv.shape[1]
    vel = uv * robot[:, None, T.R_VPREF, None]  # (B, K, 2)
    pos = robot[:, None, T.R_PX : T.R_PY + 1]
    radius = np.broadcast_to(robot[:, None, T.R_RADIUS], (b, k))
    hpos = humans[:, None, :, T.H_PX : T.H_PY + 1]
    hvel = humans[:, None, :, T.H_VX : T.H_VY + 1]
    if humans.shape[1]:
        gaps = min_separation(pos, vel, radius, hpos, hvel, humans[:, None, :, T.H_RADIUS], time_step_s)
        if (humans[..., T.H_RADIUS] < 0).any():  # rows of no one (absent from a replayed scene)
            gaps = np.where(humans[:, None, :, T.H_RADIUS] >= 0, gaps, np.inf)
        dmin = gaps.min(axis=-1)
    else:
        dmin = np.full((b, k), np.inf)
    nxt = np.repeat(robot[:, None, :], k, axis=1)
    nxt[..., T.R_PX : T.R_PY + 1] = pos + vel * time_step_s
    nxt[..., T.R_VX : T.R_VY + 1] = vel
    moving = np.hypot(vel[..., 0], vel[..., 1]) > 1e-9
    nxt[..., T.R_THETA] = np.where(moving, np.arctan2(vel[..., 1], vel[..., 0]), robot[:, None, T.R_THETA])
    goal_dist = np.hypot(nxt[..., T.R_GX] - nxt[..., T.R_PX], nxt[..., T.R_GY] - nxt[..., T.R_PY])
    reached = goal_dist < robot[:, None, T.R_RADIUS]
    nxt_h = humans.copy()
    nxt_h[..., T.H_PX : T.H_PY + 1] += humans[..., T.H_VX : T.H_VY + 1] * time_step_s
    return nxt, nxt_h, dmin, reached


def mirrored_value(net, feats: np.ndarray) -> np.ndarray:
    """(V(s) + V(M s)) / 2 in one forward pass: M reflects the scene across the robot-goal line.

    Why: the lookahead ranks candidates whose values differ by about the network's fitting
    error; a state and its mirror image have the same true value but partly independent
    errors, so their mean ranks the candidates with less noise (docs/paper-choices.md).
    """
    both = np.concatenate([feats, mirror_features(feats)], axis=0)
    v = net(both)
    return 0.5 * (v[: len(feats)] + v[len(feats) :])


class DVLPolicy:
    """Greedy one-step lookahead on a value network; all B x 81 candidates in one forward pass.

    ``slot_order="decision"`` puts each human in the same input slot for all 81
    candidates (nearest first as seen from the robot's current position), so the
    candidates are compared under one slot assignment; ``"candidate"`` sorts each
    candidate's next state by its own distances, and then candidates that reorder two
    nearly equidistant humans differ by a permutation of the MLP's input, whose
    value jumps by fitting error (docs/paper-choices.md).

    ``action_frame="goal"`` lays the 16 headings out from the direction of the goal
    (heading 0 points at it) rather than from the world x axis: the value input is
    goal-aligned anyway, the robot can always head straight at its goal, and the
    chosen labels are a function of the rotated state alone, which is what A2CMP's
    actor imitates (docs/paper-choices.md).
    """

    def __init__(
        self,
        value_net: ValueNet,
        actions: ActionSet,
        reward_cfg: RewardConfig,
        sim_cfg: SimConfig,
        heading: bool = True,
        action_frame: str = "world",
        slot_order: str = "decision",
        mirror: bool = False,
        name: str = "dvl",
        crowd: str = "exact",
        checkpoint_meta: dict | None = None,
    ) -> None:
        if action_frame not in ("world", "goal"):
            raise ValueError(f"action_frame must be 'world' or 'goal', got {action_frame!r}")
        if slot_order not in ("decision", "candidate"):
            raise ValueError(f"slot_order must be 'decision' or 'candidate', got {slot_order!r}")
        if crowd not in ("exact", "nearest"):
            raise ValueError(f"crowd must be 'exact' or 'nearest', got {crowd!r}")
        self.name = name
        self.checkpoint_meta = checkpoint_meta  # the checkpoint's metadata when loaded from one
        self.slot_order = slot_order
        self.mirror = mirror
        self.value_net = value_net
        self.actions = actions
        self.reward_cfg = reward_cfg
        self.discomfort_dist_m = sim_cfg.discomfort_dist_m
        self.heading = heading
        self.action_frame = action_frame
        self.crowd_size_free = value_net.crowd_size_free  # SARL's attention value
        n_in = None if self.crowd_size_free else value_net.input_dim
        self.n_humans = None if n_in is None else (n_in - len(SELF_FEATURES)) // len(HUMAN_FEATURES)
        # "nearest": in a larger crowd the value reads the nearest n_humans; R still checks everyone.
        self.crowd = crowd

    def in_frame(self, action_frame: str) -> DVLPolicy:
        """The same value network acting over actions laid out in another frame."""
        if action_frame not in ("world", "goal"):
            raise ValueError(f"action_frame must be 'world' or 'goal', got {action_frame!r}")
        view = copy.copy(self)
        view.action_frame = action_frame
        return view

    def frame_angle(self, robot: np.ndarray) -> np.ndarray:
        """Rotation (B,) of the action frame: the heading (unicycle), the goal direction, or 0 (world)."""
        other = goal_angle(robot) if self.action_frame == "goal" else 0.0
        return self.actions.frame_angle(robot[:, T.R_THETA], other)

    def unit_velocities(self, robot: np.ndarray) -> np.ndarray:
        """World-frame candidate velocities for v_pref = 1: (K, 2), or (B, K, 2) in a rotated frame."""
        unit = self.actions.unit_velocities
        if self.action_frame == "world" and not self.actions.relative:
            return unit
        return rotate_vectors(unit[None], self.frame_angle(robot)[:, None])

    def index_velocity(self, index: np.ndarray, robot: np.ndarray) -> np.ndarray:
        """World-frame velocities (B, 2) of action indices (B,) in this policy's action frame."""
        vel = self.actions.to_velocity(index, robot[:, T.R_VPREF])
        if self.action_frame == "world" and not self.actions.relative:
            return vel
        return rotate_vectors(vel, self.frame_angle(robot))

    def action_values(self, obs: Observation) -> np.ndarray:
        """R(s, a) + gamma^(dt v_pref) V(s'_a) for every action, shape (B, K).

        Candidates that end the episode (collision or goal) are not bootstrapped:
        their value is the terminal reward alone (CrowdNav adds V(s') there too).
        """
        if self.n_humans is not None:  # a fixed-input network
            check_crowd_size(obs, self.n_humans, "DVL", nearest=self.crowd == "nearest")
        if has_absent(obs):  # a replayed scene: present humans first; a fixed input fills empty slots with dummies
            obs = present_first(obs, self.n_humans or 0, dummies=self.n_humans is not None)
        dt = obs.time_step_s
        nxt, nxt_h, dmin, reached = lookahead(obs.robot, obs.humans, self.unit_velocities(obs.robot), dt)
        collision = dmin < 0.0
        no = np.zeros_like(collision)
        gamma = step_discount(self.reward_cfg, dt, obs.robot[:, T.R_VPREF])[:, None]
        terms = reward_terms(
            self.reward_cfg,
            dmin,
            collision,
            reached,
            no,
            self.discomfort_dist_m,
            dt,
            goal_dist_m=goal_distance(obs.robot[:, T.R_PX : T.R_PY + 1], obs.robot[:, T.R_GX : T.R_GY + 1])[:, None],
            next_goal_dist_m=goal_distance(nxt[..., T.R_PX : T.R_PY + 1], nxt[..., T.R_GX : T.R_GY + 1]),
            discount=gamma,
        )
        r = total_reward(terms)
        k = nxt.shape[1]
        hum = np.broadcast_to(nxt_h[:, None], (nxt_h.shape[0], k, *nxt_h.shape[1:]))
        order = None
        if self.slot_order == "decision" and not self.crowd_size_free and hum.shape[2]:
            # One slot per human for the whole decision: the stop candidate's nearest-first order.
            order = np.broadcast_to(nearest_first(obs.robot, nxt_h)[:, None], hum.shape[:3])
        feats = value_features(nxt, hum, self.heading, order)
        if not self.crowd_size_free:
            feats = feats[..., : self.value_net.input_dim]
        v = self.state_values(feats.astype(np.float32)).astype(np.float64)
        return r + gamma * v * ~(collision | reached)

    def state_values(self, feats: np.ndarray) -> np.ndarray:
        """V of value features (..., D); with ``mirror`` the mean of V(s) and V(M s) (see mirror_features)."""
        return mirrored_value(self.value_net, feats) if self.mirror else self.value_net(feats)

    def attention(self, obs: Observation) -> np.ndarray:
        """SARL's attention weights (B, N) over the current state's humans, in the observation's order."""
        net = self.value_net
        if not isinstance(net, AttentionValue):
            raise CrowdplanError(f"attention weights need SARL's value network, not dvl.value_net={net!r}")
        net(value_features(obs.robot, obs.humans, self.heading).astype(np.float32))
        assert net.last_attention is not None  # set by the forward pass just made
        out = np.empty(obs.humans.shape[:2])
        alpha = net.last_attention.astype(np.float64)
        np.put_along_axis(out, nearest_first(obs.robot, obs.humans), alpha, axis=1)  # features are nearest first
        return out

    def act(self, obs: Observation, rng: np.random.Generator | None = None) -> PolicyOutput:
        q = self.action_values(obs)
        idx = np.argmax(q, axis=1)
        extras = {"action_values": q, "action_frame_rad": self.frame_angle(obs.robot)}
        if self.crowd_size_free and obs.humans.shape[1]:
            extras["attention"] = self.attention(obs)
        return PolicyOutput(velocities=self.index_velocity(idx, obs.robot), action_index=idx, extras=extras)
