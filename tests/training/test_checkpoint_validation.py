"""Crafted checkpoints: damaged metadata and non-finite tensors give one-line CheckpointErrors, never a traceback."""

import json

import pytest
import torch
from safetensors import safe_open
from safetensors.torch import save_file

from crowdplan.policies.loading import load_policy
from crowdplan.training.checkpoint import WEIGHTS_DIR, CheckpointError, load_checkpoint


def _shipped(name: str) -> tuple[dict[str, torch.Tensor], dict[str, str]]:
    with safe_open(str(WEIGHTS_DIR / f"{name}.safetensors"), framework="pt") as fh:
        return {k: fh.get_tensor(k) for k in fh.keys()}, dict(fh.metadata())


def _craft(tmp_path, name: str, *, header=None, meta=None, tensors=None):
    base_tensors, base_header = _shipped(name)
    base_meta = json.loads(base_header["json"])
    head = {**base_header, **(header or {})}
    if meta is not None:
        head["json"] = meta if isinstance(meta, str) else json.dumps(meta(base_meta))
    path = tmp_path / f"crafted_{name}.safetensors"
    save_file(tensors(base_tensors) if tensors else base_tensors, str(path), metadata=head)
    return path


def _one_line(name: str, path, match: str) -> None:
    with pytest.raises(CheckpointError, match=match) as err:
        load_policy(name, path)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("header", "match"),
    [
        ({"version": "one"}, "damaged format version"),
        ({"version": "1.5"}, "damaged format version"),
        ({"version": "9" * 5000}, "damaged format version"),
        ({"version": "2"}, "newer crowdplan"),
    ],
)
def test_a_bad_version_tag(tmp_path, header, match):
    _one_line("dvl", _craft(tmp_path, "dvl", header=header), match)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda m: [1, 2, 3], "a list, not a table"),
        (lambda m: "text", "a str, not a table"),
        (lambda m: {k: v for k, v in m.items() if k != "kind"}, "'kind' must be"),
        (lambda m: {**m, "input_dim": "41"}, "'input_dim' must be an integer"),
        (lambda m: {**m, "input_dim": 41.5}, "'input_dim' must be an integer"),
        (lambda m: {**m, "input_dim": True}, "'input_dim' must be an integer"),
        (lambda m: {**m, "hidden_sizes": ["150", 100, 100]}, "'hidden_sizes' must be"),
        (lambda m: {**m, "hidden_sizes": [1.5]}, "'hidden_sizes' must be"),
        (lambda m: {**m, "hidden_sizes": 150}, "'hidden_sizes' must be"),
        (lambda m: {**m, "hidden_sizes": [10**9]}, "'hidden_sizes' must be"),
        (lambda m: {**m, "episode": "many"}, "'episode' must be"),
        (lambda m: {**m, "config_toml": 3}, "'config_toml' must be text"),
        (lambda m: {**m, "architecture": [1]}, "'architecture' must be"),
        (lambda m: {**m, "architecture": {"embed_sizes": "x"}}, "'architecture.embed_sizes' must be"),
        (lambda m: {**m, "architecture": {"unknown": [1]}}, "'architecture' must be"),
    ],
)
def test_crafted_metadata_is_refused_in_one_line(tmp_path, edit, match):
    _one_line("dvl", _craft(tmp_path, "dvl", meta=edit), match)


def test_missing_fields_and_broken_json(tmp_path):
    _one_line("dvl", _craft(tmp_path, "dvl", meta="{not json"), "damaged metadata")
    _one_line("dvl", _craft(tmp_path, "dvl", meta="[" * 100000), "damaged metadata")
    _one_line("dvl", _craft(tmp_path, "dvl", meta=lambda m: {"kind": "dvl"}), "unusable config")
    _one_line("a2cmp", _craft(tmp_path, "a2cmp", meta=lambda m: {**m, "hidden_sizes": [128, 256, 3]}), "two layer")


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
@pytest.mark.parametrize("name", ["dvl", "a2cmp", "sarl"])
def test_non_finite_weights_are_refused(tmp_path, name, value):
    def poison(tensors):
        key = sorted(tensors)[0]
        t = tensors[key].clone()
        t.view(-1)[0] = value
        return {**tensors, key: t}

    path = _craft(tmp_path, name, tensors=poison)
    with pytest.raises(CheckpointError, match="NaN or infinite value"):
        load_checkpoint(path)
    _one_line("dvl" if name == "sarl" else name, path, "NaN or infinite")


def test_a_wrong_shape_names_the_tensor_that_differs(tmp_path):
    def shrink_bias(tensors):
        return {**tensors, "model.layer0.bias": tensors["model.layer0.bias"][..., :-1].contiguous()}

    with pytest.raises(CheckpointError) as err:
        load_policy("dvl", _craft(tmp_path, "dvl", tensors=shrink_bias))
    message = str(err.value)
    assert "layer0.bias has shape" in message and "expected" in message
    got, want = message.split("has shape ")[1].split(", expected ")
    assert got != want.rstrip("'")


def test_an_extra_layer_is_not_silently_ignored(tmp_path):
    def extra(tensors):
        return {**tensors, "model.layer9.weight": torch.zeros(3)}

    _one_line("dvl", _craft(tmp_path, "dvl", tensors=extra), "layer9.weight is not a tensor")


def test_the_shipped_weights_still_load():
    for path in sorted(WEIGHTS_DIR.glob("*.safetensors")):
        tensors, meta = load_checkpoint(path)
        load_policy(meta["kind"], path)
