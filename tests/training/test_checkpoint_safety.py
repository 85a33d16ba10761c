"""Checkpoint writes are atomic and loading never unpickles (the promises of docs/reliability.md)."""

import pickle

import pytest
import torch

from crowdplan.training import checkpoint as ckpt


def test_a_write_that_dies_midway_keeps_the_old_checkpoint_and_no_tmp_file(tmp_path, monkeypatch):
    path = tmp_path / "checkpoints" / "last.safetensors"
    ckpt.save_checkpoint(path, {"w": torch.zeros(3)}, {"kind": "dvl", "episode": 1})

    def torn_write(tensors, filename, metadata=None):
        with open(filename, "wb") as fh:
            fh.write(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(ckpt, "save_file", torn_write)
    with pytest.raises(OSError):
        ckpt.save_checkpoint(path, {"w": torch.ones(3)}, {"kind": "dvl", "episode": 2})
    tensors, meta = ckpt.load_checkpoint(path)
    assert meta["episode"] == 1 and torch.equal(tensors["w"], torch.zeros(3))
    assert sorted(p.name for p in path.parent.iterdir()) == ["last.safetensors"]


class _Payload:
    def __reduce__(self):
        return (open, (str(_Payload.target), "w"))


def test_loading_a_pickle_runs_none_of_its_code(tmp_path):
    _Payload.target = tmp_path / "pwned"
    bad = tmp_path / "model.safetensors"
    bad.write_bytes(pickle.dumps(_Payload()))
    with pytest.raises(ckpt.CheckpointError, match="corrupt or not a safetensors file"):
        ckpt.load_checkpoint(bad)
    torch.save({"w": torch.zeros(1)}, bad)  # torch's own (zip + pickle) format is refused the same way
    with pytest.raises(ckpt.CheckpointError):
        ckpt.load_checkpoint(bad)
    assert not _Payload.target.exists()
