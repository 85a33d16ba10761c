"""One training run of DVL or A2CMP into a run folder: the library call behind ``crowdplan train``.

An A2CMP run with imitation records its teacher (path and content hash) in run.json
when it starts, and a resume uses that teacher: resuming with another DVL would
silently train on other demonstrations than the run began with.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from crowdplan.config import Config
from crowdplan.training.runs import RunDirError, read_run_info


def train(
    algo: str,
    cfg: Config,
    run_dir: str | Path,
    resume: bool = False,
    overwrite: bool = False,
    teacher: str | Path | None = None,
    progress: bool = True,
    workers: int = 1,
) -> Path:
    """Train ``algo`` (``dvl`` or ``a2cmp``) and return the best checkpoint's path.

    Args:
        teacher: A2CMP with imitation: the DVL run folder or checkpoint that demonstrates
            (the shipped DVL when None for a new run, the recorded teacher on resume); unused
            for DVL, A2CMP without imitation or a warm start.
        workers: processes that collect the demonstrations and, for DVL, step one ensemble member
            beside the others; the run is the same for any number.
    """
    run_dir = Path(run_dir)
    if algo == "dvl":
        from crowdplan.training.dvl import DVLTrainer

        return DVLTrainer(cfg, run_dir, resume=resume, overwrite=overwrite, progress=progress, workers=workers).train()
    from crowdplan.policies.registry import make_policy
    from crowdplan.training.a2cmp import A2CMPTrainer

    teacher_policy, info = None, None
    if cfg.a2cmp.imitation and not cfg.a2cmp.init_from:
        if resume and _past_imitation(run_dir):  # the teacher is done with; a conflicting one is still an error
            if teacher is not None:
                recorded_teacher(run_dir, teacher)
        else:
            path = recorded_teacher(run_dir, teacher) if resume else _resolve(teacher)
            info = {"teacher": teacher_record(path, run_dir)}
            teacher_policy = make_policy("dvl", cfg, path)
    return A2CMPTrainer(
        cfg,
        run_dir,
        teacher=teacher_policy,
        resume=resume,
        overwrite=overwrite,
        progress=progress,
        run_info=info,
        workers=workers,
    ).train()


def _resolve(teacher: str | Path | None) -> Path:
    from crowdplan.training.checkpoint import resolve_model_path

    return resolve_model_path("dvl", teacher)


def _past_imitation(run_dir: Path) -> bool:
    """Whether the run's last checkpoint is past the imitation phase (read from its header only)."""
    from safetensors import safe_open

    try:
        with safe_open(str(Path(run_dir) / "checkpoints" / "last.safetensors"), framework="pt") as fh:
            meta = json.loads((fh.metadata() or {}).get("json", "{}"))
    except Exception:  # missing or damaged: the trainer reports it; assume imitation is still to do
        return False
    return isinstance(meta, dict) and meta.get("stage") in ("rl", "done")


def file_sha256(path: Path) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as err:
        raise RunDirError(f"cannot read teacher checkpoint {str(path)!r}: {err.strerror}") from None


def teacher_record(path: Path, run_dir: Path) -> dict[str, str]:
    """What run.json keeps of a teacher: its absolute path, its path from the run folder, its sha256."""
    path = Path(path).resolve()
    return {
        "path": str(path),
        "relative": os.path.relpath(path, Path(run_dir).resolve()),
        "sha256": file_sha256(path),
    }


def recorded_teacher(run_dir: Path, given: str | Path | None) -> Path:
    """The teacher a resumed run must use: the recorded one; ``given`` must be the same file contents."""
    rec = read_run_info(run_dir).get("teacher")
    if not isinstance(rec, dict) or "sha256" not in rec:
        if given is None:
            raise RunDirError(
                f"{str(run_dir)!r} records no A2CMP teacher (an older crowdplan started it); "
                "pass --teacher with the DVL the run was started with"
            )
        return _resolve(given)
    if given is not None:
        path = _resolve(given)
        if file_sha256(path) != rec["sha256"]:
            raise RunDirError(
                f"--teacher {str(given)!r} is not the teacher {str(run_dir)!r} was started with ({rec['path']}); "
                "drop --teacher to resume with the recorded one"
            )
        return path
    for cand in (Path(rec.get("path", "")), Path(run_dir) / rec.get("relative", "")):
        if cand.is_file() and file_sha256(cand) == rec["sha256"]:
            return cand
    raise RunDirError(
        f"the teacher {str(run_dir)!r} was started with ({rec.get('path')}, sha256 {rec['sha256'][:12]}) is "
        "missing or has changed; pass --teacher with that DVL checkpoint"
    )
