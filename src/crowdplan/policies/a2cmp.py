"""A2CMP's robot policy: the actor's softmax over the 81 action labels (paper §IV.A).

In the robot-centred frame (the default) the actor sees the state rotated so
that the goal lies along +x, so its action labels must live in that frame too:
label k means "heading k 2pi/16 relative to the direction of the goal". The
policy rotates the chosen velocity back to the world. In the world frame the
labels are the world-frame action set, as in the env.
"""

from __future__ import annotations

import numpy as np
import torch

from crowdplan import types as T
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.base import (
    Observation,
    PolicyOutput,
    check_crowd_size,
    has_absent,
    nearest_humans,
    present_first,
)
from crowdplan.policies.features import goal_angle, joint_state, joint_state_row, nearest_first
from crowdplan.policies.networks import ActorCriticNet, NumpyForward
from crowdplan.sim.geometry import rotate_vectors


def sample_categorical(probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One draw per row of (B, K) probabilities, from the passed generator only."""
    cdf = np.cumsum(probs, axis=1)
    u = rng.random((probs.shape[0], 1)) * cdf[:, -1:]
    return np.minimum((cdf < u).sum(axis=1), probs.shape[1] - 1)


def _softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise softmax in float64 (the numpy inference paths)."""
    z = logits.astype(np.float64)
    z -= z.max(axis=1, keepdims=True)
    p = np.exp(z)
    return p / p.sum(axis=1, keepdims=True)


class A2CMPPolicy:
    """Acts greedily (evaluation, the paper's protocol) or by sampling from pi (training)."""

    def __init__(
        self,
        net: ActorCriticNet,
        actions: ActionSet,
        frame: str = "robot_centric",
        mode: str = "greedy",
        name: str = "a2cmp",
        crowd: str = "exact",
        checkpoint_meta: dict | None = None,
    ) -> None:
        if mode not in ("greedy", "sample"):
            raise ValueError(f"mode must be 'greedy' or 'sample', got {mode!r}")
        if crowd not in ("exact", "nearest"):
            raise ValueError(f"crowd must be 'exact' or 'nearest', got {crowd!r}")
        self.name = name
        self.checkpoint_meta = checkpoint_meta  # the checkpoint's metadata when loaded from one
        self.net = net
        self.actions = actions
        self.frame = frame
        self.mode = mode
        # Attention trunks read any crowd size; Table 1's MLP reads exactly the one it was trained on.
        self.n_humans = None if net.input_dim is None else (net.input_dim - T.ROBOT_DIM) // T.HUMAN_DIM
        self._frozen_fn: NumpyForward | None = None  # numpy forward of a frozen network
        self._last_attention: np.ndarray | None = None
        self.crowd = crowd  # "nearest": a fixed-input network reads the nearest n_humans of a larger crowd

    def freeze(self) -> A2CMPPolicy:
        """Act from a numpy copy of the weights (for trained models that no longer change).

        At batch size 1 PyTorch's per-call overhead is most of a decision's cost; every
        network gives its numpy twin (``numpy_forward``), built from its own torch layers.
        """
        self._frozen_fn = self.net.numpy_forward()
        return self

    def distribution(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        """Action probabilities (B, K) and state values (B,)."""
        if self.n_humans is not None:
            check_crowd_size(obs, self.n_humans, "A2CMP", nearest=self.crowd == "nearest")
            if has_absent(obs):  # a replayed scene: the nearest present humans, dummies in empty slots
                obs = present_first(obs, self.n_humans, dummies=True)
            obs = nearest_humans(obs, self.n_humans)
        if obs.robot.shape[0] == 1 and self.frame == "robot_centric":
            x = np.array([joint_state_row(obs.robot[0], obs.humans[0])], dtype=np.float32)
        else:
            x = joint_state(obs.robot, obs.humans, self.frame).astype(np.float32)
        if self._frozen_fn is not None:
            logits, value, self._last_attention = self._frozen_fn(x)
            return _softmax(logits), value.astype(np.float64)
        with torch.inference_mode():
            logits, value = self.net(torch.from_numpy(x))
            probs = torch.softmax(logits.double(), dim=-1).numpy()
        return probs, value.numpy().astype(np.float64)

    def attention(self, obs: Observation) -> np.ndarray | None:
        """The last forward pass's attention weights (B, N) in the observation's human order."""
        alpha = self._last_attention if self._frozen_fn is not None else self.net.last_attention
        if alpha is None or alpha.shape != obs.humans.shape[:2]:
            return None
        alpha = alpha.numpy() if isinstance(alpha, torch.Tensor) else alpha
        out = np.empty(alpha.shape)
        # joint_state orders humans nearest first; put each weight back on its human.
        np.put_along_axis(out, nearest_first(obs.robot, obs.humans), alpha.astype(np.float64), axis=1)
        return out

    def act(self, obs: Observation, rng: np.random.Generator) -> PolicyOutput:
        probs, value = self.distribution(obs)
        idx = sample_categorical(probs, rng) if self.mode == "sample" else np.argmax(probs, axis=1)
        frame = self.frame_angle(obs.robot)
        vel = self.to_world(self.actions.to_velocity(idx, obs.robot[:, T.R_VPREF]), robot=None, angle=frame)
        extras = {"action_probs": probs, "value": value, "action_frame_rad": frame}
        att = self.attention(obs)
        if att is not None:
            extras["attention"] = att
        return PolicyOutput(velocities=vel, action_index=idx, extras=extras)

    def index_velocity(self, index: np.ndarray, robot: np.ndarray) -> np.ndarray:
        """World-frame velocities (B, 2) of action labels (B,)."""
        return self.to_world(self.actions.to_velocity(index, robot[:, T.R_VPREF]), robot)

    def frame_angle(self, robot: np.ndarray) -> np.ndarray:
        """Rotation (...,) of the action frame: the heading (unicycle), the goal direction or 0."""
        other = goal_angle(robot) if self.frame == "robot_centric" else 0.0
        return self.actions.frame_angle(robot[..., T.R_THETA], other)

    def to_world(self, vel: np.ndarray, robot: np.ndarray | None, angle: np.ndarray | None = None) -> np.ndarray:
        """Velocities of the policy's action frame (..., 2) in the world frame (``angle``: the frame, if known)."""
        if self.frame == "world" and not self.actions.relative:
            return vel
        if angle is None:
            assert robot is not None, "to_world needs the robot states or the frame angle"
            angle = self.frame_angle(robot)
        return rotate_vectors(vel, angle)

    def labels(self, vel_world: np.ndarray, robot: np.ndarray) -> np.ndarray:
        """The policy's action labels nearest to world-frame velocities (imitation targets)."""
        vel = vel_world
        if self.frame != "world" or self.actions.relative:
            vel = rotate_vectors(vel_world, -self.frame_angle(robot))
        return self.actions.nearest(vel, robot[..., T.R_VPREF])
