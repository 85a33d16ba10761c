"""The run loop both trainers share: imitation, RL episodes, validation, checkpoints, metrics.

A trainer supplies what differs — its imitation phase, how one RL step of
episodes is collected and learned from, its periodic network sync, its
greedy policy and its checkpoint contents — and this class runs the rest
the same way for both.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

from crowdplan.training.common import better, progress_bar, validate
from crowdplan.training.runs import MetricsWriter


class TrainingLoop:
    """Base of :class:`~crowdplan.training.dvl.DVLTrainer` and :class:`~crowdplan.training.a2cmp.A2CMPTrainer`.

    Subclasses set ``self.cfg``, ``self.run_dir``, ``self.progress``, ``self.stage``
    (``il``/``rl``/``done``), ``self.episode``, ``self.best`` and ``self.elapsed_s``, and
    a ``schedule`` section with ``rl_episodes``, ``validation_every``,
    ``validation_cases`` and ``checkpoint_every``.
    """

    label = "training"
    schedule = None  # the algorithm's config section

    # -- what each algorithm supplies ---------------------------------------------------------
    def imitation(self) -> None:
        raise NotImplementedError

    def rl_episodes(self) -> Iterator[dict]:
        """Run the next episode(s), learn from them, advance ``self.episode`` and yield one metrics row each."""
        raise NotImplementedError

    def sync(self) -> None:
        """Called after every episode: the algorithm's periodic network copy."""
        raise NotImplementedError

    def greedy_policy(self):
        raise NotImplementedError

    def _save(self, which: str) -> None:
        raise NotImplementedError

    # -- the shared loop ----------------------------------------------------------------------
    def train(self) -> Path:
        """Run (or finish) every phase; returns the path of the best checkpoint."""
        t0 = time.perf_counter() - self.elapsed_s
        if self.stage == "il":
            self.imitation()
        sched = self.schedule
        metrics = MetricsWriter(self.run_dir / "metrics.jsonl", keep_until_episode=self.episode)
        val_log = MetricsWriter(self.run_dir / "validation.jsonl", keep_until_episode=self.episode or -1)
        if self.episode == 0 and sched.validation_cases:
            self._validate(val_log)  # the imitation-only model competes for "best" too
        bar = progress_bar(sched.rl_episodes, self.episode, f"{self.label} reinforcement learning", self.progress)
        try:
            while self.episode < sched.rl_episodes:
                for row in self.rl_episodes():
                    metrics.write(row)
                    bar.update(1)
                    self.sync()
                    if sched.validation_cases and self.episode % sched.validation_every == 0:
                        self._validate(val_log)
                    if self.episode % sched.checkpoint_every == 0:
                        metrics.flush()
                        val_log.flush()
                        self._save("last")
        finally:
            bar.close()
            self.elapsed_s = time.perf_counter() - t0
            metrics.close()
            val_log.close()
        self.stage = "done"
        self._save("last")
        best = self.run_dir / "checkpoints" / "best.safetensors"
        if not best.is_file():
            self._save("best")
        return best

    def _validate(self, val_log: MetricsWriter) -> None:
        """Greedy validation; the best model so far (by mean return, then success) is kept."""
        summary = validate(self.cfg, self.greedy_policy(), self.schedule.validation_cases)
        val_log.write({"episode": self.episode, **summary})
        val_log.flush()
        if better(summary, self.best):
            self.best = summary
            self._save("best")
