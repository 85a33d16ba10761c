"""Run logs as data: JSONL rows (metrics, validation) written so that a kill never corrupts them.

A resumed run truncates its log back to its checkpoint's episode; a torn last line
(a kill in the middle of a write) is dropped, damage anywhere else is a one-line
error, and a log whose episodes repeat or go backwards is refused by every reader.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from crowdplan.errors import CrowdplanError
from crowdplan.training.tracking import open_tracker


class LogError(CrowdplanError):
    """A run's JSONL log is damaged or was written by two processes."""


def write_atomic(path: Path, text: str) -> None:
    """Write a small file through a temporary sibling and ``os.replace``: a kill leaves the old or the new."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class MetricsWriter:
    """Appends one JSON object per line; on resume keeps only rows up to the checkpoint's episode."""

    def __init__(self, path: str | Path, keep_until_episode: int | None = None) -> None:
        self.path = Path(path)
        if keep_until_episode is not None and self.path.exists():
            kept = [
                r for r in read_jsonl(self.path, tolerate_torn_end=True) if r.get("episode", 0) <= keep_until_episode
            ]
            check_episode_order(kept, self.path)
            write_atomic(self.path, "".join(json.dumps(r) + "\n" for r in kept))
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


def read_jsonl(path: str | Path, tolerate_torn_end: bool = False) -> list[dict]:
    """Rows of a JSONL log; a damaged line is a one-line error.

    ``tolerate_torn_end``: a last line without its newline that does not parse is what a
    kill in the middle of a write leaves; it is dropped (the checkpoint predates it anyway).
    """
    p = Path(path)
    if not p.is_file():
        return []
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise LogError(f"cannot read {str(p)!r}: {err}") from None
    lines = text.split("\n")
    rows = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            if tolerate_torn_end and n == len(lines):  # no newline after it: torn by a kill
                continue
            raise LogError(f"{str(p)!r} line {n} is damaged (not JSON); repair or delete that line") from None
        if not isinstance(row, dict):
            raise LogError(f"{str(p)!r} line {n} is not a JSON object; repair or delete that line")
        rows.append(row)
    return rows


def check_episode_order(rows: list[dict], path: str | Path) -> None:
    """Refuse a log whose episodes repeat or go backwards: two writers, or a merge of two runs."""
    last = None
    for n, row in enumerate(rows, 1):
        ep = row.get("episode")
        if not isinstance(ep, int) or isinstance(ep, bool):
            raise LogError(f"{str(path)!r} row {n} has no integer episode")
        if last is not None and ep <= last:
            raise LogError(
                f"{str(path)!r} row {n}: episode {ep} after episode {last} (duplicated or out of order; "
                "two processes wrote this run?)"
            )
        last = ep
