"""The benchmark suite's per-cell metrics: outcome rates with CIs, time with a CI, and social metrics.

Definitions (docs/benchmark.md), each per episode and then averaged over a cell's episodes:

- minimum separation: the smallest gap between the robot's and any human's surface over the
  episode (closest approach within each step, as the collision check measures it);
- personal-space intrusions: the share of the episode's steps whose separation is below
  ``sim.discomfort_dist_m``, and the number of intrusions (a run of such steps counts once);
- path irregularity: the mean absolute angle (rad) between the robot's velocity and the
  straight line from the robot to its goal, over the steps where it moves; 0 drives straight
  at the goal, pi/2 sideways. A planner that must round a wall pays for it here too.

The summary's outcome rates carry 95% Wilson intervals; the navigation time (successes only)
carries a 95% Student-t interval on its mean. Separate from :mod:`crowdplan.evaluation.metrics`
so that ``crowdplan evaluate``'s summaries and CSV keep their keys.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from crowdplan.evaluation.metrics import wilson_interval
from crowdplan.rollout import EpisodeRecord
from crowdplan.sim.obstacles import sweep_distance
from crowdplan.types import R_GX, R_GY, R_PX, R_PY, R_RADIUS, Outcome

MOVING_MPS = 0.01  # slower steps have no direction and are left out of the path irregularity


def min_separation(rec: EpisodeRecord) -> float:
    """Smallest robot-to-human surface gap over the episode (m); inf with no humans or no steps."""
    return float(rec.min_separation_m.min()) if rec.steps and rec.min_separation_m.size else math.inf


def intrusion_share(rec: EpisodeRecord, personal_m: float) -> float:
    """Share of the episode's steps with a human closer than ``personal_m`` to the robot's surface."""
    return float(np.mean(rec.min_separation_m < personal_m)) if rec.steps else 0.0


def intrusion_count(rec: EpisodeRecord, personal_m: float) -> int:
    """How many times the robot enters a human's personal space (a run of intruding steps is one)."""
    inside = np.asarray(rec.min_separation_m < personal_m, dtype=np.int8)
    return int(np.count_nonzero(np.diff(np.concatenate([[0], inside])) == 1))


def path_irregularity(rec: EpisodeRecord) -> float:
    """Mean absolute angle (rad) between the velocity and the direction to the goal over moving steps.

    NaN if the robot never moves.
    """
    vel = np.asarray(rec.velocities, dtype=float)
    to_goal = rec.robot[:-1, R_GX : R_GY + 1] - rec.robot[:-1, R_PX : R_PY + 1]
    speed = np.hypot(vel[:, 0], vel[:, 1])
    dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
    ok = (speed > MOVING_MPS) & (dist > 1e-9)
    if not ok.any():
        return math.nan
    cos = np.sum(vel[ok] * to_goal[ok], axis=1) / (speed[ok] * dist[ok])
    return float(np.mean(np.arccos(np.clip(cos, -1.0, 1.0))))


def hit_obstacle(rec: EpisodeRecord) -> bool:
    """Whether the episode ended in a collision with a static obstacle (its last step's swept path)."""
    if rec.outcome is not Outcome.COLLISION or not len(rec.obstacle_segments) or not rec.steps:
        return False
    p = rec.robot[-2:, R_PX : R_PY + 1]
    return bool(sweep_distance(p[0], p[1], rec.obstacle_segments).min() <= rec.robot[0, R_RADIUS] + 1e-9)


# Student's t 0.975 quantiles for 1-9 degrees of freedom (standard tables).
_T975 = (12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622)


def t_quantile_975(df: int) -> float:
    """The 0.975 quantile of Student's t with ``df`` degrees of freedom.

    The table below 10; from 10 on the Cornish-Fisher expansion round the normal
    quantile, within 1e-5 of the tables.
    """
    if df < 1:
        return math.nan
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959963984540054
    g1 = (z**3 + z) / 4
    g2 = (5 * z**5 + 16 * z**3 + 3 * z) / 96
    g3 = (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384
    g4 = (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / 92160
    return z + g1 / df + g2 / df**2 + g3 / df**3 + g4 / df**4


def mean_ci95(values: Sequence[float]) -> tuple[float, list[float]]:
    """The mean and its 95% Student-t interval; NaN without values, a zero-width interval for one."""
    x = np.asarray(values, dtype=float)
    if not len(x):
        return math.nan, [math.nan, math.nan]
    mean = float(x.mean())
    if len(x) == 1:
        return mean, [mean, mean]
    half = t_quantile_975(len(x) - 1) * float(x.std(ddof=1)) / math.sqrt(len(x))
    return mean, [mean - half, mean + half]


def _rate(flags: Sequence[bool]) -> tuple[float, list[float]]:
    n, k = len(flags), int(sum(flags))
    return (k / n if n else 0.0), list(wilson_interval(k, n))


def _mean(values: Sequence[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def cell_summary(records: Sequence[EpisodeRecord], personal_m: float) -> dict:
    """One benchmark cell's results as plain data (keys in docs/benchmark.md)."""
    outcomes = [r.outcome for r in records]
    out: dict = {"episodes": len(records)}
    for name, outcome in (("success", Outcome.SUCCESS), ("collision", Outcome.COLLISION), ("timeout", Outcome.TIMEOUT)):
        out[f"{name}_rate"], out[f"{name}_ci95"] = _rate([o is outcome for o in outcomes])
    out["obstacle_collision_rate"] = _rate([hit_obstacle(r) for r in records])[0]
    out["nav_time_s"], out["nav_time_ci95"] = mean_ci95([r.time_s for r in records if r.outcome is Outcome.SUCCESS])
    out["min_separation_m"] = _mean([min_separation(r) for r in records])
    out["intrusion_share"] = _mean([intrusion_share(r, personal_m) for r in records])
    out["intrusions_per_episode"] = _mean([float(intrusion_count(r, personal_m)) for r in records])
    out["path_irregularity_rad"] = _mean([path_irregularity(r) for r in records])
    return out
