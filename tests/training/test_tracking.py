"""TensorBoard event files mirror metrics.jsonl, and training does not need TensorBoard."""

from __future__ import annotations

import builtins
import json

import pytest

from crowdplan.training import tracking
from crowdplan.training.runs import MetricsWriter
from crowdplan.training.tracking import NullTracker, open_tracker, tensorboard_dir


def _scalars(jsonl):
    accumulator = pytest.importorskip("tensorboard.backend.event_processing.event_accumulator")
    acc = accumulator.EventAccumulator(str(tensorboard_dir(jsonl)))
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def test_metrics_rows_become_namespaced_scalars(tmp_path):
    pytest.importorskip("torch.utils.tensorboard")
    writer = MetricsWriter(tmp_path / "metrics.jsonl")
    for ep in (1, 2):
        writer.write({"episode": ep, "return": 0.5 * ep, "outcome": "success", "done": True, "nan": float("nan")})
    writer.close()
    assert _scalars(tmp_path / "metrics.jsonl") == {"train/return": [(1, 0.5), (2, 1.0)]}
    assert len((tmp_path / "metrics.jsonl").read_text().splitlines()) == 2  # the JSONL record is unchanged


def test_resume_drops_replayed_episodes_from_tensorboard_too(tmp_path):
    pytest.importorskip("torch.utils.tensorboard")
    path = tmp_path / "validation.jsonl"
    writer = MetricsWriter(path)
    for ep in (1, 2, 3):
        writer.write({"episode": ep, "success_rate": 0.1 * ep})
    writer.close()
    writer = MetricsWriter(path, keep_until_episode=1)  # resumed from the episode-1 checkpoint
    writer.write({"episode": 2, "success_rate": 0.9})
    writer.close()
    assert [json.loads(line)["episode"] for line in path.read_text().splitlines()] == [1, 2]
    assert _scalars(path) == {"validation/success_rate": [(1, pytest.approx(0.1)), (2, pytest.approx(0.9))]}


def test_without_tensorboard_training_logs_only_jsonl(tmp_path, monkeypatch):
    real_import = builtins.__import__

    def no_tensorboard(name, *args, **kwargs):
        if name.startswith("torch.utils.tensorboard"):
            raise ImportError("TensorBoard logging requires TensorBoard")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_tensorboard)
    assert isinstance(open_tracker(tmp_path / "metrics.jsonl"), NullTracker)
    writer = MetricsWriter(tmp_path / "metrics.jsonl")
    writer.write({"episode": 1, "return": 1.0})
    writer.close()
    assert (tmp_path / "metrics.jsonl").read_text().strip() == '{"episode": 1, "return": 1.0}'
    assert not (tmp_path / "tensorboard").exists()


def test_unknown_stems_keep_their_own_namespace(tmp_path):
    assert tracking.TAG_PREFIX["metrics"] == "train"
    assert tensorboard_dir(tmp_path / "extra.jsonl") == tmp_path / "tensorboard" / "extra"
