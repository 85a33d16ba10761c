from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import save_file

from crowdplan.training.checkpoint import CheckpointError, load_checkpoint, rng_from_json, rng_to_json, save_checkpoint


def test_round_trip(tmp_path):
    path = tmp_path / "c.safetensors"
    save_checkpoint(path, {"w": torch.arange(4.0)}, {"kind": "dvl", "episode": 3})
    tensors, meta = load_checkpoint(path, kind="dvl")
    assert meta["episode"] == 3
    assert torch.equal(tensors["w"], torch.arange(4.0))
    assert [p.name for p in tmp_path.iterdir()] == ["c.safetensors"]  # no temporary left behind


def test_wrong_kind_foreign_and_corrupt_files_give_one_line_errors(tmp_path):
    path = tmp_path / "c.safetensors"
    save_checkpoint(path, {"w": torch.zeros(1)}, {"kind": "dvl"})
    with pytest.raises(CheckpointError, match="not a 'a2cmp' model"):
        load_checkpoint(path, kind="a2cmp")
    foreign = tmp_path / "foreign.safetensors"
    save_file({"w": torch.zeros(1)}, str(foreign))
    with pytest.raises(CheckpointError, match="not a crowdplan checkpoint"):
        load_checkpoint(foreign)
    corrupt = tmp_path / "corrupt.safetensors"
    corrupt.write_bytes(b"\x00garbage" * 10)
    with pytest.raises(CheckpointError, match="corrupt") as err:
        load_checkpoint(corrupt)
    assert "\n" not in str(err.value)
    pickle_file = tmp_path / "model.pt"
    torch.save({"w": torch.zeros(1)}, pickle_file)
    with pytest.raises(CheckpointError):
        load_checkpoint(pickle_file)
    with pytest.raises(CheckpointError, match="does not exist"):
        load_checkpoint(tmp_path / "missing.safetensors")


def test_rng_state_round_trip():
    rng = np.random.default_rng(5)
    rng.random(3)
    clone = rng_from_json(rng_to_json(rng))
    assert rng.random() == clone.random()


def test_a_bare_name_of_shipped_weights_resolves_to_the_package_file(tmp_path, monkeypatch):
    from crowdplan.training.checkpoint import WEIGHTS_DIR, resolve_model_path

    assert resolve_model_path("a2cmp", "a2cmp_attention") == WEIGHTS_DIR / "a2cmp_attention.safetensors"
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a2cmp_attention").mkdir()  # a folder of that name in the working directory wins
    with pytest.raises(CheckpointError, match="holds no checkpoint"):
        resolve_model_path("a2cmp", "a2cmp_attention")
    assert resolve_model_path("a2cmp", "no_such_weights") == Path("no_such_weights")  # then a missing file
