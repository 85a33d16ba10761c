"""The single reward implementation (paper Eq. 20), used by the env, training and lookahead.

Order of checks: collision, then goal, then discomfort; a timeout adds
``cfg.timeout`` (0 by default). The paper prints the discomfort term as
``-0.1 - d/2``, which would reward getting closer; the default ``crowdnav`` form is
``(d - 0.2) * 0.5 * dt`` (the reward of the code the paper built on), and ``cadrl`` is
CADRL's intended ``-0.1 + d/2``.
See docs/paper-choices.md.
"""

from __future__ import annotations

import numpy as np

from crowdplan.config import RewardConfig

TERMS = ("collision", "success", "discomfort", "timeout")


def reward_terms(
    cfg: RewardConfig,
    min_separation_m: np.ndarray,
    collision: np.ndarray,
    reached_goal: np.ndarray,
    timeout: np.ndarray,
    discomfort_dist_m: float,
    time_step_s: float,
) -> dict[str, np.ndarray]:
    """Named reward terms; at most one of collision/success/discomfort is non-zero per element."""
    d = np.asarray(min_separation_m, dtype=float)
    collision = np.asarray(collision, dtype=bool)
    success = np.asarray(reached_goal, dtype=bool) & ~collision
    close = ~collision & ~success & (d < discomfort_dist_m)
    if cfg.discomfort_form == "cadrl":
        penalty = -0.1 + d / 2.0
    elif cfg.discomfort_form == "crowdnav":
        penalty = (d - discomfort_dist_m) * 0.5 * time_step_s
    else:
        penalty = np.zeros_like(d)
    return {
        "collision": np.where(collision, cfg.collision, 0.0),
        "success": np.where(success, cfg.success, 0.0),
        "discomfort": np.where(close, penalty, 0.0),
        "timeout": np.where(np.asarray(timeout, dtype=bool), cfg.timeout, 0.0),
    }


def total_reward(terms: dict[str, np.ndarray]) -> np.ndarray:
    """Sum of the named terms."""
    return sum(terms[k] for k in TERMS)


def step_discount(cfg: RewardConfig, time_step_s: float, v_pref: float | np.ndarray) -> np.ndarray:
    """Per-step discount gamma ** (dt * v_pref) (Eq. 10 and 19)."""
    return np.power(cfg.discount, time_step_s * np.asarray(v_pref, dtype=float))
