"""Training among obstacles (``map_aware``) and across the benchmark's worlds (``mixture``), for A2CMP and SARL.

A planner trained in one world is judged in eighteen (docs/benchmark.md), so the
robust planner trains in all of them: every RL episode is drawn in one cell of
:data:`crowdplan.evaluation.benchmark.CELLS`, chosen at random, with the human
radii of §IV.B (0.3-0.5 m; the groups cell keeps its own range). The cells'
training cases come from the training stream, so they never repeat a test case.
The choice of cell is a function of (seed, episode) alone: a resumed run draws
the same cells, and no other stream of randomness moves.

Through :class:`~crowdplan.policies.map_aware.MapAware` the network reads views, not
raw states; they are stored padded to one width (:func:`state_width`), so that
minibatches of mixed crowd sizes stack.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from crowdplan.config import Config
from crowdplan.envs.observation import n_observed_obstacles
from crowdplan.evaluation.benchmark import CELLS, cell_config
from crowdplan.evaluation.metrics import summarize
from crowdplan.policies.attention import pad_entities
from crowdplan.policies.base import Policy
from crowdplan.rollout import Case, EpisodeRecord, cases_for, run_episodes
from crowdplan.training.common import transitions
from crowdplan.types import Outcome, joint_state_dim

TRAIN_RADII = "world.human_radius_range=[0.3,0.5]"  # §IV.B: humans of radius 0.3-0.5 m in training
_SALT = 0x6D6978  # keeps the cell draws apart from every other stream of the seed


class Mixture:
    """The suite's cells as training worlds, and which one each episode uses."""

    def __init__(self, cfg: Config) -> None:
        self.names = list(CELLS)
        self.configs = [
            cell_config(cfg, c, () if any("human_radius_range" in o for o in CELLS[c]) else (TRAIN_RADII,))
            for c in self.names
        ]
        self.seed = cfg.seed

    @property
    def entities(self) -> int:
        """The most entities (humans and obstacle edges) any cell shows the network: the padded width."""
        return max(c.sim.n_humans + n_observed_obstacles(c.world) for c in self.configs)

    def pick(self, episode: int) -> int:
        """The cell of RL episode ``episode`` (uniform over the cells)."""
        return int(np.random.default_rng([self.seed, _SALT, episode]).integers(len(self.names)))

    def run(self, policy: Policy, first: int, count: int, stream: int, rng: np.random.Generator) -> list[EpisodeRecord]:
        """RL episodes ``first..first+count-1``, each in its cell; a cell's episodes side by side, in order."""
        cells: dict[int, list[int]] = {}
        for episode in range(first, first + count):
            cells.setdefault(self.pick(episode), []).append(episode)
        records: dict[int, EpisodeRecord] = {}
        for cell, episodes in cells.items():  # cells in the order of their first episode
            cases = [Case("train", e, stream) for e in episodes]
            records.update(zip(episodes, run_episodes(self.configs[cell], policy, cases, rng, len(cases)), strict=True))
        return [records[e] for e in range(first, first + count)]

    def validate(self, policy: Policy, n_cases: int) -> dict:
        """Greedy validation over the cells, ``n_cases`` in all (at least one per cell): means over the
        cells, and each cell's success under ``cells`` (which worlds a run is weak in)."""
        per = max(1, n_cases // len(self.names))
        keys = ("success_rate", "collision_rate", "timeout_rate", "nav_time_s", "mean_return")
        rows = []
        for cfg in self.configs:
            recs = run_episodes(cfg, policy, cases_for("val", per), np.random.default_rng(0), batch_size=per)
            rows.append(summarize(recs, cfg.reward, cfg.sim.discomfort_dist_m))
        means = {k: _mean([r[k] for r in rows]) for k in keys}
        return {**means, "cells": {n: float(r["success_rate"]) for n, r in zip(self.names, rows, strict=True)}}


def _mean(values: list[float]) -> float:
    """Mean over the cells that have the value (a cell with no success has no navigation time)."""
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def entities(cfg: Config, mixture: Mixture | None, map_aware: bool) -> int:
    """The most entities (humans, and obstacle edges through MapAware) any training world shows."""
    if mixture is not None:
        return mixture.entities
    return cfg.sim.n_humans + (n_observed_obstacles(cfg.world) if map_aware else 0)


def state_width(cfg: Config, mixture: Mixture | None) -> int:
    """Values per stored A2CMP state: the joint state of the most entities any training world shows."""
    return joint_state_dim(entities(cfg, mixture, cfg.a2cmp.map_aware))


def seen_transitions(
    rec: EpisodeRecord, encode: Callable, cfg: Config, width: int, pad: Callable = pad_entities
) -> dict[str, np.ndarray]:
    """Transitions in the views MapAware recorded at each decision, padded to ``width`` values by ``pad``.

    The state an episode ends in was never shown, so a goal or collision (terminal, its
    value 0) repeats the last view, and a timeout drops its last step, whose target would
    bootstrap from that unseen state.
    """
    seen = pad(encode(rec.extras["seen_robot"], rec.extras["seen_humans"]), width)
    tr = transitions(rec, encode, cfg, states=np.concatenate([seen, seen[-1:]]))
    if rec.outcome == Outcome.TIMEOUT:
        tr = {k: v[:-1] for k, v in tr.items()}
    return tr
