"""Run folders: the one place that creates, reopens, locks and replaces them.

What it promises (docs/reliability.md): crowdplan deletes only folders it created
and only when they hold nothing but what it writes there; one process writes a
folder at a time, under an OS lock that the kernel drops when the process dies;
and a kill leaves nothing that blocks the next start or resume.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import sys
import time
from pathlib import Path
from typing import IO, Any

from crowdplan.config import Config, save_config
from crowdplan.errors import CrowdplanError
from crowdplan.paths import check_output_dir
from crowdplan.provenance import provenance
from crowdplan.training.logs import MetricsWriter, write_atomic  # noqa: F401  (MetricsWriter: its old home)
from crowdplan.training.longer import record_longer_schedule

try:  # POSIX; elsewhere runs are not locked (documented in docs/reliability.md)
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

MARKER = ".crowdplan-run"  # written first into every folder crowdplan creates: {"kind": "train" | "reproduce"}
LOCK = ".crowdplan.lock"  # flock'ed by the one process writing the folder; holds its pid

# Everything crowdplan writes into a folder of each kind: top-level files, sub-folders of
# files (by name pattern) and sub-folders that are runs of their own. Anything else is the user's.
_CHECKPOINT = re.compile(r"[\w-]+\.safetensors(\.[\w-]+\.tmp)?")
LAYOUTS: dict[str, dict[str, Any]] = {
    "train": {
        "files": {"run.json", "config.toml", "metrics.jsonl", "validation.jsonl"},
        "dirs": {"checkpoints": _CHECKPOINT},
        "runs": {},
        "trees": {"tensorboard": re.compile(r"(metrics|validation)/events\.out\.tfevents\.[\w.-]+")},
    },
    "reproduce": {
        "files": {"pipeline.json", "config.toml", "a2cmp_noil.log", "report.html", "report.md"},
        "dirs": {
            "eval": re.compile(r"(summary(_100)?\.json|table3\.md|records_\w+\.npz)"),
            "figures": re.compile(r"[\w-]+\.(png|json)"),
            "report_files": re.compile(r"[\w.-]+\.(png|gif)"),
        },
        "runs": {"dvl": "train", "a2cmp": "train", "a2cmp_noil": "train"},
        "trees": {},
    },
}
_LEGACY = {"train": "run.json", "reproduce": "pipeline.json"}  # folders written before the marker existed


class RunDirError(CrowdplanError):
    """A run folder cannot be used as asked."""


class RunFolder:
    """A run folder this process holds the lock of; :meth:`release` (or process exit) frees it."""

    def __init__(self, path: Path, kind: str, fresh: bool, lock: IO | None) -> None:
        self.path, self.kind, self.fresh = path, kind, fresh
        self._lock = lock

    def release(self) -> None:
        if self._lock is not None:
            self._lock.close()  # closing the descriptor drops the flock
            self._lock = None


def owner_kind(path: Path) -> str | None:
    """``train`` or ``reproduce`` for a folder crowdplan created, else None.

    A folder from before the marker counts by its run.json / pipeline.json; whatever
    deletes also checks :func:`foreign_entries`.
    """
    marker = path / MARKER
    if marker.is_file():
        try:
            kind = json.loads(marker.read_text()).get("kind")
        except (json.JSONDecodeError, UnicodeDecodeError, AttributeError):
            return None
        return kind if kind in LAYOUTS else None
    return next((kind for kind, name in _LEGACY.items() if (path / name).is_file()), None)


def foreign_entries(path: Path, kind: str, prefix: str = "") -> list[str]:
    """Entries under ``path`` that a ``kind`` folder never holds (relative paths): the user's files."""
    layout, out = LAYOUTS[kind], []
    for entry in sorted(path.iterdir()):
        name, rel = entry.name, f"{prefix}{entry.name}"
        if entry.is_symlink():
            out.append(rel)
        elif entry.is_dir() and name in layout["runs"]:
            out.extend(foreign_entries(entry, layout["runs"][name], f"{rel}/"))
        elif entry.is_dir() and name in layout["trees"]:  # files at any depth, by relative path
            pattern = layout["trees"][name]
            out.extend(
                f"{rel}/{f.relative_to(entry).as_posix()}"
                for f in sorted(entry.rglob("*"))
                if f.is_symlink() or (not f.is_dir() and not pattern.fullmatch(f.relative_to(entry).as_posix()))
            )
        elif entry.is_dir() and name in layout["dirs"]:
            pattern = layout["dirs"][name]
            out.extend(
                f"{rel}/{f.name}" for f in sorted(entry.iterdir()) if not (f.is_file() and pattern.fullmatch(f.name))
            )
        elif not (entry.is_file() and (name in (MARKER, LOCK) or name in layout["files"] or _is_tmp_of(name, layout))):
            out.append(rel)
    return out


def _is_tmp_of(name: str, layout: dict) -> bool:
    return name.endswith(".tmp") and name[: -len(".tmp")] in layout["files"]


def _holds_results(path: Path) -> bool:
    """A folder with any checkpoint holds training worth keeping; one without is a failed or killed start."""
    return any(path.rglob("*.safetensors"))


def lock_folder(path: Path) -> IO | None:
    """Take the folder's exclusive lock or raise a one-line error naming the process that holds it."""
    if fcntl is None:  # pragma: no cover
        return None
    try:
        fh = open(path / LOCK, "a+")
    except OSError as err:
        raise RunDirError(f"cannot write to run folder {str(path)!r}: {err.strerror}") from None
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.seek(0)
        pid = fh.read().strip() or "?"
        fh.close()
        raise RunDirError(
            f"run folder {str(path)!r} is in use by another crowdplan process (pid {pid}); "
            "wait for it to finish or stop it, then --resume"
        ) from None
    fh.seek(0)
    fh.truncate()
    fh.write(f"{os.getpid()}\n")
    fh.flush()
    return fh


def open_run(path: str | Path, kind: str, resume: bool, overwrite: bool) -> RunFolder:
    """Create, replace (``overwrite``) or reopen (``resume``) a run folder and lock it for this process.

    A folder is replaced only when crowdplan created it and it holds nothing but what
    crowdplan writes; a folder without any checkpoint (a start that failed or was killed
    early) is replaced without ``overwrite``, so it never blocks the corrected rerun.
    """
    path = Path(path)
    if resume and overwrite:
        raise RunDirError("pass either --resume or --overwrite, not both")
    if not resume:
        check_output_dir(path, "run folder")  # a file in the way, a read-only or full disk: before any work
    if resume:
        if not path.is_dir() or owner_kind(path) != kind:
            what = "reproduce folder (no pipeline.json)" if kind == "reproduce" else "run folder (no run.json)"
            raise RunDirError(f"cannot resume {str(path)!r}: it is not a crowdplan {what}")
        folder = RunFolder(path, kind, False, lock_folder(path))
        _remove_stale_tmp(path)
        return folder
    if path.is_dir() and any(p.name != LOCK for p in path.iterdir()):
        owner = owner_kind(path)
        if owner is None:
            raise RunDirError(
                f"{str(path)!r} already exists and is not a crowdplan run folder; crowdplan deletes only "
                "folders it created: pick another output folder"
            )
        if owner != kind:
            raise RunDirError(f"{str(path)!r} is a crowdplan {owner} folder, not a {kind} folder; pick another one")
        lock = lock_folder(path)
        try:
            if _holds_results(path) and not overwrite:
                raise RunDirError(
                    f"run folder {str(path)!r} already exists; pass --resume to continue it or --overwrite to "
                    "start again"
                )
            foreign = foreign_entries(path, kind)
            if foreign:
                shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
                raise RunDirError(
                    f"run folder {str(path)!r} holds files crowdplan did not write ({shown}); "
                    "move them out or pick another output folder"
                )
            _clear(path, kind)
        except BaseException:
            if lock is not None:
                lock.close()
            raise
    else:
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise RunDirError(f"cannot create run folder {str(path)!r}: {err.strerror}") from None
        lock = lock_folder(path)
    (path / MARKER).write_text(json.dumps({"kind": kind, "created": time.strftime("%Y-%m-%dT%H:%M:%S")}) + "\n")
    return RunFolder(path, kind, True, lock)


def _clear(path: Path, kind: str) -> None:
    """Delete a checked crowdplan folder's contents, keeping the lock file this process holds."""
    layout = LAYOUTS[kind]
    held = [lock_folder(path / name) for name in layout["runs"] if (path / name).is_dir()]  # no live sub-run
    try:
        for entry in path.iterdir():
            if entry.name == LOCK:
                continue
            if entry.is_dir():
                shutil.rmtree(entry)
            else:
                entry.unlink()
    finally:
        for fh in held:
            if fh is not None:
                fh.close()


def _remove_stale_tmp(path: Path) -> None:
    """Half-written checkpoints of a killed writer; only the lock holder may remove them."""
    for tmp in (path / "checkpoints").glob("*.tmp"):
        tmp.unlink(missing_ok=True)
    for name in LAYOUTS["train"]["files"] | LAYOUTS["reproduce"]["files"]:
        (path / f"{name}.tmp").unlink(missing_ok=True)


def prepare_run_dir(
    path: str | Path, cfg: Config, algo: str, resume: bool, overwrite: bool, info: dict[str, Any] | None = None
) -> RunFolder:
    """Open a training-run folder (see :func:`open_run`); a new one gets config.toml and run.json.

    A resumed one whose ``cfg`` asks for more RL episodes records them (crowdplan.training.longer).

    ``info`` adds entries to run.json (e.g. the A2CMP teacher).
    """
    folder = open_run(path, "train", resume, overwrite)
    try:
        if not folder.fresh:
            record_longer_schedule(folder.path, cfg, "dvl" if algo == "dvl" else "a2cmp")  # under the lock
        else:
            save_config(cfg, folder.path / "config.toml")
            record = {
                "algo": algo,
                "seed": cfg.seed,
                "command": " ".join(sys.argv),
                "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
                **provenance(),  # versions, git commit, host
                **(info or {}),
            }
            write_atomic(folder.path / "run.json", json.dumps(record, indent=2) + "\n")
    except BaseException:
        folder.release()
        raise
    return folder


def read_run_info(path: str | Path) -> dict[str, Any]:
    """A training run's run.json ({} when missing or unreadable)."""
    try:
        info = json.loads((Path(path) / "run.json").read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError):
        return {}
    return info if isinstance(info, dict) else {}
