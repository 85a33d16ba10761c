"""The whole paper, end to end: ORCA demos -> DVL -> DVL demos -> A2CMP (+ ablation) -> evaluation -> report.

Every stage writes into one folder and records its status in ``pipeline.json``,
so a killed run continues where it stopped (``resume=True``): finished stages
are skipped and a half-trained network resumes from its last checkpoint.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
from dataclasses import replace
from multiprocessing.context import SpawnProcess
from pathlib import Path
from typing import Any

from crowdplan.config import Config, save_config
from crowdplan.config.legacy import load_stored_config
from crowdplan.errors import CrowdplanError
from crowdplan.processes import die_with_parent
from crowdplan.training.checkpoint import CheckpointError, load_checkpoint
from crowdplan.training.logs import write_atomic
from crowdplan.training.runs import open_run

STAGES = ("dvl", "a2cmp", "a2cmp_noil", "evaluate", "figures", "report")
EVAL_POLICIES = ("orca", "straight", "dvl", "a2cmp", "a2cmp_noil", "a2cmp_sampled")


def run_status(run_dir: Path) -> str:
    """``missing``, ``partial`` (resumable) or ``done`` for a training-run folder."""
    last = run_dir / "checkpoints" / "last.safetensors"
    if not last.is_file():
        return "missing" if not (run_dir / "run.json").is_file() else "partial"
    try:
        _, meta = load_checkpoint(last)
    except CheckpointError:
        return "partial"
    return "done" if meta.get("stage") == "done" else "partial"


class Pipeline:
    """``crowdplan reproduce`` as a library object."""

    def __init__(
        self,
        cfg: Config,
        out: str | Path,
        resume: bool = False,
        overwrite: bool = False,
        episodes: int = 500,
        progress: bool = True,
        parallel: bool = True,
        report_animations: int = 2,
        report_frames: int | None = 80,
    ) -> None:
        self.cfg = cfg
        # GIF encoding dominates the report stage: --quick asks for fewer, shorter animations.
        self.report_animations, self.report_frames = report_animations, report_frames
        self.out = Path(out)
        self.episodes = episodes
        self.progress = progress
        # The ablation needs no teacher, so it can train beside DVL on a second core.
        self.parallel = parallel and (os.cpu_count() or 1) >= 2
        self._side: SpawnProcess | None = None  # the ablation's process when it trains alongside DVL
        self.state: dict[str, Any]  # pipeline.json
        self.folder = open_run(self.out, "reproduce", resume, overwrite)
        try:
            if self.folder.fresh:
                self.state = {"seed": cfg.seed, "episodes": episodes, "stages": {}, "seconds": {}}
                save_config(cfg, self.out / "config.toml")
                self._write_state()
            else:
                self.state = _read_state(self.out)
                self.cfg = load_stored_config(self.out / "config.toml")
                self.episodes = int(self.state.get("episodes", episodes))  # the run's own count, as its config
        except BaseException:
            self.folder.release()
            raise

    def _write_state(self) -> None:
        write_atomic(self.out / "pipeline.json", json.dumps(self.state, indent=2) + "\n")

    def _say(self, msg: str) -> None:
        if self.progress:
            print(f"[reproduce] {msg}", flush=True)

    def run(self) -> Path:
        """Run every unfinished stage; returns the report path."""
        t_all = time.perf_counter()
        done = self.state["stages"]
        try:
            if self.parallel and done.get("dvl") != "done" and done.get("a2cmp_noil") != "done":
                self._start_ablation()
            for stage in STAGES:
                if done.get(stage) == "done":
                    self._say(f"{stage}: done already")
                    continue
                self._say(f"{stage}: running")
                t0 = time.perf_counter()
                getattr(self, f"_stage_{stage}")()
                done[stage] = "done"
                self.state["seconds"][stage] = self.state["seconds"].get(stage, 0.0) + time.perf_counter() - t0
                self._write_state()
            self.state["seconds"]["total_this_call"] = time.perf_counter() - t_all
            self._write_state()
        finally:
            if self._side is not None and self._side.is_alive():
                self._side.terminate()  # its last checkpoint stays; --resume continues it
                self._side.join()
            self.folder.release()
        return self.out / "report.html"

    # -- training stages -----------------------------------------------------------------------
    def _train(self, algo: str, run_dir: Path, cfg: Config, teacher: Path | None = None, workers: int = 1) -> None:
        from crowdplan.training.train import train

        status = run_status(run_dir)
        if status == "done":
            return
        train(
            algo,
            cfg,
            run_dir,
            resume=status == "partial",
            overwrite=False,
            teacher=str(teacher) if teacher else None,
            progress=self.progress,
            workers=workers,
        )

    def _stage_dvl(self) -> None:
        # A second process steps one ensemble member; it shares a core with the ablation until that is done.
        self._train("dvl", self.out / "dvl", self.cfg, workers=2 if self.parallel else 1)

    def _stage_a2cmp(self) -> None:
        # The demonstrations take both cores once the ablation beside DVL is done (the same records on any).
        free = self.parallel and (self._side is None or not self._side.is_alive())
        self._train("a2cmp", self.out / "a2cmp", self.cfg, teacher=self.out / "dvl", workers=2 if free else 1)

    def _ablation_cfg(self) -> Config:
        return replace(self.cfg, a2cmp=replace(self.cfg.a2cmp, imitation=False))

    def _start_ablation(self) -> None:
        """Train A2CMP without IL in a second process while DVL trains in this one."""
        log = self.out / "a2cmp_noil.log"
        self._say(f"a2cmp_noil: training alongside dvl (log: {log})")
        ctx = multiprocessing.get_context("spawn")  # a fresh interpreter: no inherited BLAS or torch threads
        self._side = ctx.Process(
            target=_train_logged,
            args=(self._ablation_cfg(), self.out / "a2cmp_noil", log, os.getpid()),
            daemon=True,
        )
        self._side.start()

    def _stage_a2cmp_noil(self) -> None:
        if self._side is None:
            self._train("a2cmp", self.out / "a2cmp_noil", self._ablation_cfg())
            return
        self._side.join()
        if self._side.exitcode != 0 or run_status(self.out / "a2cmp_noil") != "done":
            raise CrowdplanError(
                f"the ablation run (A2CMP without IL) failed with exit code {self._side.exitcode}; "
                f"see {self.out / 'a2cmp_noil.log'}, then rerun with --resume"
            )
        _, meta = load_checkpoint(self.out / "a2cmp_noil" / "checkpoints" / "last.safetensors")
        self.state["seconds"]["a2cmp_noil_alongside_dvl"] = meta.get("elapsed_s")

    # -- evaluation and figures ------------------------------------------------------------------
    def _policy(self, name: str):
        from crowdplan.policies.registry import make_policy

        if name in ("orca", "straight"):
            return make_policy(name, self.cfg)
        model = {"dvl": "dvl", "a2cmp": "a2cmp", "a2cmp_noil": "a2cmp_noil", "a2cmp_sampled": "a2cmp"}[name]
        kind = "dvl" if name == "dvl" else "a2cmp"
        mode = "sample" if name == "a2cmp_sampled" else "greedy"
        return make_policy(kind, self.cfg, self.out / model, mode=mode, label=name)

    def _stage_evaluate(self) -> None:
        from crowdplan.evaluation.runner import evaluate
        from crowdplan.evaluation.table import table3
        from crowdplan.records import save_records
        from crowdplan.visualization.seed_files import PAPER_CASES, first_cases, write_table3_pages

        ev = self.out / "eval"
        ev.mkdir(exist_ok=True)
        full, first100 = {}, {}
        for name in EVAL_POLICIES:
            result = evaluate(self.cfg, self._policy(name), self.episodes, "test", progress=self.progress)
            full[name] = result.summary
            first100[name] = first_cases(result.records, result.summary, self.cfg)
            save_records(result.records[:PAPER_CASES], ev / f"records_{name}.npz", self.cfg)
        (ev / "summary.json").write_text(json.dumps(full, indent=2) + "\n")
        write_table3_pages(ev, full, first100, self.episodes)
        self._say("\n" + table3(full))

    def _stage_figures(self) -> None:
        from crowdplan.visualization.seed_files import write_figures

        write_figures(self.out)

    def _stage_report(self) -> None:
        from crowdplan.visualization.report import write_report

        write_report(
            self.out,
            self.out / "report.html",
            animations=self.report_animations,
            max_frames=self.report_frames,
            progress=self.progress,
        )


def _train_logged(cfg: Config, run_dir: Path, log: Path, parent_pid: int) -> None:
    """A training stage in a child process, its output in ``log``; resumes a partial run.

    The child dies with its parent (:func:`die_with_parent`): an orphan would keep writing
    the run folder while a later ``--resume`` starts another writer beside it.
    """
    die_with_parent(parent_pid)
    from crowdplan.training.train import train

    with open(log, "a", buffering=1) as fh:
        sys.stdout = sys.stderr = fh
        status = run_status(run_dir)
        if status != "done":
            train("a2cmp", cfg, run_dir, resume=status == "partial", overwrite=False, teacher=None, progress=False)


def check_resumable(out: Path, cfg: Config, episodes: int) -> None:
    """Refuse to continue a reproduce folder under other settings or another test-case count than asked."""
    state = _read_state(out)
    if load_stored_config(out / "config.toml") != cfg:
        raise CrowdplanError(
            f"{str(out)!r} was started with other settings (its config.toml); pass the same settings, or another --out"
        )
    if int(state.get("episodes", -1)) != episodes:
        raise CrowdplanError(
            f"{str(out)!r} evaluates {state.get('episodes')} test cases per policy, not {episodes}; "
            f"pass --episodes {state.get('episodes')} or another --out"
        )


def _read_state(out: Path) -> dict[str, Any]:
    """pipeline.json of a run being resumed, or a one-line error."""
    try:
        state = json.loads((out / "pipeline.json").read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError):
        state = None
    if not isinstance(state, dict) or not isinstance(state.get("stages"), dict):
        raise CrowdplanError(
            f"cannot resume {str(out)!r}: its pipeline.json is missing or damaged; start again with --overwrite"
        )
    state.setdefault("seconds", {})
    return state
