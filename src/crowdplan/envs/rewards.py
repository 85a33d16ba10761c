"""The single reward implementation (paper Eq. 20), used by the env, training and lookahead.

Order of checks: collision, then goal, then discomfort; a timeout adds
``cfg.timeout`` (0 by default). The paper prints the discomfort term as
``-0.1 - d/2``, which would reward getting closer; the default ``crowdnav`` form is
``(d - 0.2) * 0.5 * dt`` (the reward of the code the paper built on), and ``cadrl`` is
CADRL's intended ``-0.1 + d/2``.
See docs/paper-choices.md.

``reward.shaping = "progress"`` adds the potential-based term of Ng, Harada and
Russell (1999), F = gamma_step Phi(s') - Phi(s) with Phi = -coef * distance to the
goal and Phi = 0 after a collision or the goal (absorbing states). Discounted over an
episode F telescopes to gamma^T Phi(s_T) - Phi(s_0), so every policy's return moves by
the same amount from a given start and the optimal policies are those of the paper's
reward. A timeout is a truncation, not an absorbing state, so Phi keeps its value there.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TypeVar

import numpy as np

from crowdplan.config import RewardConfig

TERMS = ("collision", "success", "discomfort", "timeout", "shaping")
Term = TypeVar("Term", np.ndarray, float)


def reward_terms(
    cfg: RewardConfig,
    min_separation_m: np.ndarray,
    collision: np.ndarray,
    reached_goal: np.ndarray,
    timeout: np.ndarray,
    discomfort_dist_m: float,
    time_step_s: float,
    *,
    goal_dist_m: np.ndarray | None = None,
    next_goal_dist_m: np.ndarray | None = None,
    discount: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Named reward terms; at most one of collision/success/discomfort is non-zero per element.

    The goal distances before and after the step and the per-step discount are needed
    only by ``reward.shaping = "progress"``.
    """
    d = np.asarray(min_separation_m, dtype=float)
    collision = np.asarray(collision, dtype=bool)
    success = np.asarray(reached_goal, dtype=bool) & ~collision
    close = ~collision & ~success & (d < discomfort_dist_m)
    penalty = discomfort_penalty(cfg.discomfort_form, d, discomfort_dist_m, time_step_s)
    return {
        "collision": np.where(collision, cfg.collision, 0.0),
        "success": np.where(success, cfg.success, 0.0),
        "discomfort": np.where(close, penalty, 0.0),
        "timeout": np.where(np.asarray(timeout, dtype=bool), cfg.timeout, 0.0),
        "shaping": shaping_term(cfg, goal_dist_m, next_goal_dist_m, collision | success, discount, d.shape),
    }


def one_step_terms(
    cfg: RewardConfig,
    min_separation_m: float,
    collision: bool,
    reached_goal: bool,
    timeout: bool,
    discomfort_dist_m: float,
    time_step_s: float,
    shaping: float = 0.0,
) -> dict[str, float]:
    """:func:`reward_terms` of one episode on Python floats (the single env's step; no numpy per-call cost).

    The same arithmetic gives the same doubles; ``shaping`` is the term :func:`shaping_term` computed.
    """
    success = reached_goal and not collision
    close = not collision and not success and min_separation_m < discomfort_dist_m
    penalty = discomfort_penalty(cfg.discomfort_form, min_separation_m, discomfort_dist_m, time_step_s)
    return {
        "collision": float(cfg.collision) if collision else 0.0,
        "success": float(cfg.success) if success else 0.0,
        "discomfort": float(penalty) if close else 0.0,
        "timeout": float(cfg.timeout) if timeout else 0.0,
        "shaping": shaping,
    }


def discomfort_penalty(form: str, d, discomfort_dist_m: float, time_step_s: float):
    """The discomfort term at surface gap ``d`` (a float or an array), before the check that d is close."""
    if form == "cadrl":
        return -0.1 + d / 2.0
    if form == "crowdnav":
        return (d - discomfort_dist_m) * 0.5 * time_step_s
    return 0.0


def shaping_term(cfg: RewardConfig, goal_dist_m, next_goal_dist_m, terminated, discount, shape) -> np.ndarray:
    """F = gamma_step Phi(s') - Phi(s), Phi(s) = -coef * goal distance, Phi = 0 once terminated; zeros when off."""
    if cfg.shaping == "none":
        return np.zeros(shape)
    if goal_dist_m is None or next_goal_dist_m is None or discount is None:
        raise ValueError(f"reward.shaping={cfg.shaping!r} needs goal_dist_m, next_goal_dist_m and discount")
    phi = -cfg.shaping_coef * np.asarray(goal_dist_m, dtype=float)
    phi_next = np.where(terminated, 0.0, -cfg.shaping_coef * np.asarray(next_goal_dist_m, dtype=float))
    return np.broadcast_to(np.asarray(discount, dtype=float) * phi_next - phi, shape).copy()


def goal_distance(robot_pos: np.ndarray, robot_goal: np.ndarray) -> np.ndarray:
    """Centre-to-goal distance (..., ) of positions and goals (..., 2): the shaping potential's argument."""
    delta = np.asarray(robot_goal, dtype=float) - np.asarray(robot_pos, dtype=float)
    return np.hypot(delta[..., 0], delta[..., 1])


def total_reward(terms: Mapping[str, Term]) -> Term:
    """Sum of the named terms (arrays, or the floats of :func:`one_step_terms`), in :data:`TERMS` order."""
    return sum(terms[k] for k in TERMS)  # type: ignore[return-value]  # starts at int 0; adding a term keeps its type


def step_discount(cfg: RewardConfig, time_step_s: float, v_pref: float | np.ndarray) -> np.ndarray:
    """Per-step discount gamma ** (dt * v_pref) (Eq. 10 and 19)."""
    return np.power(cfg.discount, time_step_s * np.asarray(v_pref, dtype=float))
