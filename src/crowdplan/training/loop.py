"""The run both trainers share, phase by phase: imitation, the RL episode loop, the trained network.

Algorithm 1 (DVL) and Algorithm 3 (A2CMP) have the same shape: learn from
demonstrations, then for M episodes act, store the episode, update the network
and, every K episodes, the target; finally return the network. This class runs
that shape; a trainer supplies each step (its docstrings cite the algorithm's
lines). What neither algorithm writes, crowdplan adds here the same way for
both: greedy validation (the best model is kept), resumable checkpoints and
metrics logs.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from pathlib import Path

from crowdplan.config import A2CMPConfig, Config, DVLConfig
from crowdplan.policies.base import Policy
from crowdplan.training.common import better, progress_bar, validate
from crowdplan.training.logs import MetricsWriter
from crowdplan.training.mixture import Mixture
from crowdplan.training.runs import RunFolder, prepare_run_dir


class TrainingLoop:
    """Base of :class:`~crowdplan.training.dvl.DVLTrainer` and :class:`~crowdplan.training.a2cmp.A2CMPTrainer`.

    A subclass's constructor sets the attributes below; ``schedule`` is its algorithm's
    config section (``rl_episodes``, ``validation_every``, ``validation_cases``,
    ``checkpoint_every``).
    """

    label = "training"
    cfg: Config
    schedule: DVLConfig | A2CMPConfig
    run_dir: Path
    progress: bool  # show progress bars
    stage: str  # "il", "rl" or "done": the phase a resumed run continues from
    episode: int  # RL episodes finished
    best: dict | None  # the best validation summary so far
    il_summary: dict | None  # what imitation (or a warm start) left, for checkpoints
    mixture: Mixture | None = None  # the suite's worlds, when each episode is drawn in one of them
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

    def open_run_dir(
        self, path: str | Path, cfg: Config, algo: str, resume: bool, overwrite: bool, info: dict | None = None
    ) -> Path:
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
        """Phase 1: demonstrations, imitation, targets and memory initialised (sets ``stage = "rl"``)."""
        raise NotImplementedError

    def rl_episodes(self) -> Iterator[dict]:
        """One RL episode: act, store it if qualified, update the network; advance ``episode``, yield its row."""
        raise NotImplementedError

    def sync(self) -> None:
        """Called after every episode: the target update every K episodes."""
        raise NotImplementedError

    def greedy_policy(self) -> Policy:
        """What validation scores and the checkpoint ships."""
        raise NotImplementedError

    def _save(self, which: str) -> None:
        raise NotImplementedError

    def validation_summary(self) -> dict:
        """Greedy validation of the current network (a trainer of several worlds validates in each)."""
        if self.mixture is not None:
            return self.mixture.validate(self.greedy_policy(), self.schedule.validation_cases)
        return validate(self.cfg, self.greedy_policy(), self.schedule.validation_cases)

    def cell_field(self, episode: int) -> dict[str, str]:
        """The metrics row's ``cell`` of RL episode ``episode`` (its suite cell), or nothing without a mixture."""
        return {} if self.mixture is None else {"cell": self.mixture.names[self.mixture.pick(episode)]}

    def batch_length(self, size: int, period: int) -> int:
        """Episodes to act side by side now: up to ``size``, never past the end, a multiple of
        ``period`` (the acting network changes there) or a checkpoint (a resumed run starts a batch
        there, so it draws what an unbroken run draws)."""
        e, sched = self.episode, self.schedule
        ends = [(e // p + 1) * p for p in (period, sched.checkpoint_every)]
        return max(1, min(size, sched.rl_episodes - e, *(end - e for end in ends)))

    # -- the phases ---------------------------------------------------------------------------
    def train(self) -> Path:
        """Run (or finish) every phase; returns the path of the best checkpoint. Releases the folder's lock."""
        self._elapsed_before, self._clock = self.elapsed_s, time.perf_counter()
        try:
            if self.stage == "il":  # a resumed run past imitation skips it
                self.imitation()
            self.reinforcement_learning()
            return self.finish()
        finally:
            self.elapsed_s = self.elapsed_s  # stop the clock
            self.release()

    def reinforcement_learning(self) -> None:
        """Phase 2, the episode loop (Algorithm 1 lines 4-14, Algorithm 3 lines 5-28).

        Each episode: :meth:`rl_episodes` acts, stores and updates; :meth:`sync` updates
        the target on its period; then validation and a checkpoint on theirs. The model
        imitation left is validated first, so it competes for "best" too.
        """
        sched = self.schedule
        metrics = MetricsWriter(self.run_dir / "metrics.jsonl", keep_until_episode=self.episode)
        val_log = MetricsWriter(self.run_dir / "validation.jsonl", keep_until_episode=self.episode or -1)
        if self.episode == 0 and sched.validation_cases:
            self._validate(val_log)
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

    def finish(self) -> Path:
        """Phase 3, return the network (Algorithm 1 line 15, Algorithm 3 line 29): the best checkpoint's path.

        ``last`` is written after ``stage = "done"``: a kill before it resumes and finishes again.
        """
        self.stage = "done"
        best = self.run_dir / "checkpoints" / "best.safetensors"
        if not best.is_file():
            self._save("best")
        self._save("last")
        return best

    def _validate(self, val_log: MetricsWriter) -> None:
        """Greedy validation; the best model so far (by mean return, then success) is kept."""
        summary = self.validation_summary()
        val_log.write({"episode": self.episode, **summary})
        val_log.flush()
        if better(summary, self.best):
            self.best = summary
            self._save("best")
