"""The run loop both trainers share: imitation, RL episodes, validation, checkpoints, metrics.

A trainer supplies what differs — its imitation phase, how one RL step of
episodes is collected and learned from, its periodic network sync, its
greedy policy and its checkpoint contents — and this class runs the rest
the same way for both.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from pathlib import Path

from crowdplan.training.common import better, progress_bar, validate
from crowdplan.training.logs import MetricsWriter
from crowdplan.training.runs import RunFolder, prepare_run_dir


class TrainingLoop:
    """Base of :class:`~crowdplan.training.dvl.DVLTrainer` and :class:`~crowdplan.training.a2cmp.A2CMPTrainer`.

    Subclasses set ``self.cfg``, ``self.run_dir``, ``self.progress``, ``self.stage``
    (``il``/``rl``/``done``), ``self.episode``, ``self.best`` and ``self.elapsed_s``, and
    a ``schedule`` section with ``rl_episodes``, ``validation_every``,
    ``validation_cases`` and ``checkpoint_every``.
    """

    label = "training"
    schedule = None  # the algorithm's config section
    folder: RunFolder | None = None
    _elapsed_before = 0.0  # training seconds of earlier calls (resumes), from the checkpoint
    _clock: float | None = None  # perf_counter() when this call's training began

    @property
    def elapsed_s(self) -> float:
        """Training seconds over every call so far, this one included: what checkpoints record."""
        running = time.perf_counter() - self._clock if self._clock is not None else 0.0
        return self._elapsed_before + running

    @elapsed_s.setter
    def elapsed_s(self, value: float) -> None:
        self._elapsed_before, self._clock = float(value), None

    def open_run_dir(self, path, cfg, algo: str, resume: bool, overwrite: bool, info: dict | None = None) -> Path:
        """Create or reopen the run folder and hold its lock until :meth:`train` returns (or this process dies)."""
        self.folder = prepare_run_dir(path, cfg, algo, resume, overwrite, info)
        return self.folder.path

    def release(self) -> None:
        """Give up the run folder's lock (another process may then resume it)."""
        if self.folder is not None:
            self.folder.release()

    def note_missing_checkpoint(self, resume: bool) -> None:
        """A resume that finds no last checkpoint starts over; say so rather than do it silently."""
        if resume and not (self.run_dir / "checkpoints" / "last.safetensors").is_file():
            print(
                f"crowdplan: note: {str(self.run_dir)!r} has no checkpoints/last.safetensors (stopped before its "
                "first checkpoint); training starts from the beginning",
                file=sys.stderr,
            )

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
        """Run (or finish) every phase; returns the path of the best checkpoint. Releases the folder's lock."""
        self._elapsed_before, self._clock = self.elapsed_s, time.perf_counter()
        try:
            return self._train()
        finally:
            self.elapsed_s = self.elapsed_s  # stop the clock
            self.release()

    def _train(self) -> Path:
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
            metrics.close()
            val_log.close()
        self.stage = "done"
        best = self.run_dir / "checkpoints" / "best.safetensors"
        if not best.is_file():
            self._save("best")
        self._save("last")  # last: a kill before this line resumes and finishes again
        return best

    def _validate(self, val_log: MetricsWriter) -> None:
        """Greedy validation; the best model so far (by mean return, then success) is kept."""
        summary = validate(self.cfg, self.greedy_policy(), self.schedule.validation_cases)
        val_log.write({"episode": self.episode, **summary})
        val_log.flush()
        if better(summary, self.best):
            self.best = summary
            self._save("best")
