"""TensorBoard event files beside the JSONL metrics, for people who watch runs with TensorBoard.

The JSONL files stay the record (figures and reports read them); the event files are a view of the
same rows. ``tensorboard`` is an optional extra (``pip install crowdplan[tensorboard]``): without
it every call here is a no-op and training is unchanged.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

# metrics.jsonl -> "train/...", validation.jsonl -> "validation/...": the namespaces TensorBoard groups by.
TAG_PREFIX = {"metrics": "train", "validation": "validation"}


class NullTracker:
    """Used when TensorBoard is not installed."""

    def write(self, row: dict[str, Any]) -> None:
        pass

    def flush(self) -> None:
        pass

    def close(self) -> None:
        pass


class TensorBoardTracker:
    """Scalars of each JSONL row, stepped by the row's ``episode``."""

    def __init__(self, writer: Any, prefix: str) -> None:
        self._writer = writer
        self._prefix = prefix

    def write(self, row: dict[str, Any]) -> None:
        step = int(row.get("episode", 0))
        for key, value in row.items():
            if key == "episode" or isinstance(value, bool) or not isinstance(value, (int, float)):
                continue
            if math.isfinite(value):
                self._writer.add_scalar(f"{self._prefix}/{key}", value, step)

    def flush(self) -> None:
        self._writer.flush()

    def close(self) -> None:
        self._writer.close()


def tensorboard_dir(jsonl_path: str | Path) -> Path:
    """Where the events of one JSONL file go: ``<run>/tensorboard/<file stem>/``."""
    p = Path(jsonl_path)
    return p.parent / "tensorboard" / p.stem


def open_tracker(jsonl_path: str | Path, keep_until_episode: int | None = None) -> NullTracker | TensorBoardTracker:
    """A tracker for the rows written to ``jsonl_path``.

    On resume (``keep_until_episode`` given) TensorBoard is told to drop the events past that
    episode, as :class:`~crowdplan.training.runs.MetricsWriter` drops the JSONL rows, so replayed
    episodes do not show twice.
    """
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # the optional extra is not installed
        return NullTracker()
    purge = None if keep_until_episode is None else keep_until_episode + 1
    stem = Path(jsonl_path).stem
    writer = SummaryWriter(log_dir=str(tensorboard_dir(jsonl_path)), purge_step=purge)
    return TensorBoardTracker(writer, TAG_PREFIX.get(stem, stem))
