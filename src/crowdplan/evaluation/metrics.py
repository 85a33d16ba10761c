"""Pure metric functions over episode records (paper Table 3 and the field's usual extras)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from crowdplan.config import RewardConfig
from crowdplan.envs.rewards import step_discount
from crowdplan.rollout import EpisodeRecord
from crowdplan.types import R_PX, R_PY, R_VPREF


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95% Wilson score interval of a proportion (well behaved near 0 and 1)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def discounted_return(rec: EpisodeRecord, reward_cfg: RewardConfig) -> float:
    """sum_t gamma^(t dt v_pref) r_t, CrowdNav's cumulative reward."""
    g = float(step_discount(reward_cfg, rec.time_step_s, rec.robot[0, R_VPREF]))
    return float(np.sum(rec.rewards * g ** np.arange(rec.steps)))


def path_length(rec: EpisodeRecord) -> float:
    """Distance the robot travelled (m)."""
    return float(np.linalg.norm(np.diff(rec.robot[:, [R_PX, R_PY]], axis=0), axis=1).sum())


def episode_row(rec: EpisodeRecord, reward_cfg: RewardConfig, discomfort_dist_m: float) -> dict:
    """One row of the per-episode CSV."""
    return {
        "phase": rec.case.phase,
        "case": rec.case.index,
        "outcome": rec.outcome.name.lower(),
        "time_s": rec.time_s,
        "steps": rec.steps,
        "return": discounted_return(rec, reward_cfg),
        "min_separation_m": float(rec.min_separation_m.min()) if rec.steps else math.inf,
        "discomfort_steps": int(np.sum(rec.min_separation_m < discomfort_dist_m)),
        "path_length_m": path_length(rec),
    }


def summarize(records: Sequence[EpisodeRecord], reward_cfg: RewardConfig, discomfort_dist_m: float) -> dict:
    """Success/collision/timeout rates, times and comfort over a set of episodes."""
    return summarize_rows([episode_row(r, reward_cfg, discomfort_dist_m) for r in records])


def summarize_rows(rows: Sequence[dict]) -> dict:
    """:func:`summarize` from per-episode rows alone, so evaluation shards need to send back only rows."""
    n = len(rows)
    outcomes = [row["outcome"] for row in rows]
    n_succ = outcomes.count("success")
    succ = [row for row in rows if row["outcome"] == "success"]
    total_steps = sum(row["steps"] for row in rows)
    finite_sep = [row["min_separation_m"] for row in rows if math.isfinite(row["min_separation_m"])]
    lo, hi = wilson_interval(n_succ, n)
    return {
        "episodes": n,
        "success_rate": n_succ / n if n else 0.0,
        "success_ci95": [lo, hi],
        "collision_rate": outcomes.count("collision") / n if n else 0.0,
        "timeout_rate": outcomes.count("timeout") / n if n else 0.0,
        "nav_time_s": float(np.mean([row["time_s"] for row in succ])) if succ else math.nan,
        "discomfort_frequency": sum(row["discomfort_steps"] for row in rows) / max(total_steps, 1),
        "mean_min_separation_m": float(np.mean(finite_sep)) if finite_sep else math.nan,
        "mean_return": float(np.mean([row["return"] for row in rows])) if rows else math.nan,
        "path_length_m": float(np.mean([row["path_length_m"] for row in succ])) if succ else math.nan,
    }
