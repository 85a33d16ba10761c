"""Run folders: creation rules, resolved config, provenance and metrics as data (JSONL)."""

from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path
from typing import Any

from crowdplan.config import Config, save_config
from crowdplan.errors import CrowdplanError
from crowdplan.provenance import provenance
from crowdplan.training.tracking import open_tracker


class RunDirError(CrowdplanError):
    """A run folder cannot be used as asked."""


def prepare_run_dir(path: str | Path, cfg: Config, algo: str, resume: bool, overwrite: bool) -> Path:
    """Create (or reopen for --resume) a run folder, refusing to clobber silently."""
    path = Path(path)
    if resume and overwrite:
        raise RunDirError("pass either --resume or --overwrite, not both")
    exists = path.exists() and any(path.iterdir())
    if resume:
        if not (path / "run.json").is_file():
            raise RunDirError(f"cannot resume {str(path)!r}: it is not a crowdplan run folder (no run.json)")
        return path
    if exists:
        if not overwrite:
            raise RunDirError(
                f"run folder {str(path)!r} already exists; pass --resume to continue it or --overwrite to start again"
            )
        shutil.rmtree(path)
    path.mkdir(parents=True, exist_ok=True)
    save_config(cfg, path / "config.toml")
    info = {
        "algo": algo,
        "seed": cfg.seed,
        "command": " ".join(sys.argv),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S"),
        **provenance(),  # versions, git commit, host
    }
    (path / "run.json").write_text(json.dumps(info, indent=2) + "\n")
    return path


class MetricsWriter:
    """Appends one JSON object per line; on resume drops rows past the checkpoint."""

    def __init__(self, path: str | Path, keep_until_episode: int | None = None) -> None:
        self.path = Path(path)
        if keep_until_episode is not None and self.path.exists():
            rows = [json.loads(line) for line in self.path.read_text().splitlines() if line.strip()]
            kept = [r for r in rows if r.get("episode", 0) <= keep_until_episode]
            self.path.write_text("".join(json.dumps(r) + "\n" for r in kept))
        elif keep_until_episode is None and self.path.exists():
            self.path.unlink()
        self._fh = open(self.path, "a")
        self._tracker = open_tracker(self.path, keep_until_episode)  # TensorBoard, when installed

    def write(self, row: dict[str, Any]) -> None:
        self._fh.write(json.dumps(row) + "\n")
        self._tracker.write(row)

    def flush(self) -> None:
        self._fh.flush()
        self._tracker.flush()

    def close(self) -> None:
        self._fh.close()
        self._tracker.close()


def read_jsonl(path: str | Path) -> list[dict]:
    p = Path(path)
    if not p.is_file():
        return []
    return [json.loads(line) for line in p.read_text().splitlines() if line.strip()]
