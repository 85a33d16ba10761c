"""Checkpoints as safetensors files: tensors plus JSON metadata, written atomically.

Loading never unpickles anything. A checkpoint holds named tensors (network
weights, optimiser buffers, replay memory, RNG states) and one JSON document
(format tag, kind, counters, config as TOML, numpy RNG state, provenance).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import safe_open
from safetensors.torch import save_file

from crowdplan.errors import CrowdplanError

FORMAT = "crowdplan-checkpoint"
VERSION = 1
WEIGHTS_DIR = Path(__file__).resolve().parent.parent / "weights"


class CheckpointError(CrowdplanError):
    """A checkpoint is missing, corrupt, foreign or of the wrong kind."""


def save_checkpoint(path: str | Path, tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> None:
    """Write atomically: a temporary file in the same folder, then ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = {"format": FORMAT, "version": str(VERSION), "json": json.dumps(meta)}
    clean = {k: v.detach().contiguous().cpu() for k, v in tensors.items()}
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        save_file(clean, tmp, metadata=header)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the usual permissions
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def load_checkpoint(path: str | Path, kind: str | None = None) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Read a checkpoint; raise a one-line :class:`CheckpointError` for anything wrong with it."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {str(path)!r} does not exist")
    try:
        with safe_open(str(path), framework="pt") as fh:
            header = fh.metadata() or {}
            tensors = {k: fh.get_tensor(k) for k in fh.keys()}
    except Exception as err:  # safetensors raises several types for damaged files
        raise CheckpointError(
            f"checkpoint {str(path)!r} is corrupt or not a safetensors file ({type(err).__name__})"
        ) from None
    if header.get("format") != FORMAT:
        raise CheckpointError(f"{str(path)!r} is not a crowdplan checkpoint (no '{FORMAT}' tag)")
    version = str(header.get("version", ""))
    if not version.isdigit() or len(version) > 6:
        raise CheckpointError(f"checkpoint {str(path)!r} has a damaged format version {version[:20]!r}")
    if int(version) > VERSION:
        raise CheckpointError(f"{str(path)!r} was written by a newer crowdplan (format {version}); upgrade")
    try:
        meta = json.loads(header["json"])
    except (KeyError, ValueError, RecursionError):
        raise CheckpointError(f"checkpoint {str(path)!r} has damaged metadata") from None
    _check_meta(meta, path)
    if kind is not None and meta.get("kind") != kind:
        raise CheckpointError(f"{str(path)!r} holds a {meta.get('kind')!r} model, not a {kind!r} model")
    _check_finite(tensors, path)
    return tensors, meta


_ARCH_KEYS = ("embed_sizes", "score_sizes", "feature_sizes", "value_sizes", "attention_hidden")
_MAX_INPUT_DIM = 100_000


def _is_count(value: Any, lo: int, hi: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi


def _sizes_ok(value: Any) -> bool:
    from crowdplan.config.limits import MAX_LAYER_WIDTH, MAX_LAYERS

    items = value if isinstance(value, list) else [value]
    return 1 <= len(items) <= MAX_LAYERS and all(_is_count(v, 1, MAX_LAYER_WIDTH) for v in items)


def _check_meta(meta: Any, path: Path) -> None:
    """The metadata fields a policy is rebuilt from must have their types, so a crafted file gives one line."""

    def bad(key: str, want: str) -> CheckpointError:
        return CheckpointError(f"checkpoint {str(path)!r} has damaged metadata: {key!r} must be {want}")

    if not isinstance(meta, dict):
        raise CheckpointError(f"checkpoint {str(path)!r} has damaged metadata (a {type(meta).__name__}, not a table)")
    if not isinstance(meta.get("kind"), str):
        raise bad("kind", "a model name such as 'dvl'")
    for key in ("config_toml", "encoder", "value_net", "stage"):
        if meta.get(key) is not None and not isinstance(meta[key], str):
            raise bad(key, "text")
    if meta.get("input_dim") is not None and not _is_count(meta["input_dim"], 1, _MAX_INPUT_DIM):
        raise bad("input_dim", f"an integer in [1, {_MAX_INPUT_DIM}]")
    for key in ("episode", "seed"):
        if key in meta and not _is_count(meta[key], 0, 2**63 - 1):
            raise bad(key, "a non-negative integer")
    if "hidden_sizes" in meta and not (isinstance(meta["hidden_sizes"], list) and _sizes_ok(meta["hidden_sizes"])):
        raise bad("hidden_sizes", "a list of positive layer widths")
    if meta["kind"] == "a2cmp" and len(meta.get("hidden_sizes") or [0, 0]) != 2:
        raise bad("hidden_sizes", "two layer widths for an A2CMP network (Table 1)")
    arch = meta.get("architecture")
    if arch is not None:
        if not isinstance(arch, dict) or not set(arch) <= set(_ARCH_KEYS):
            raise bad("architecture", f"a table of {', '.join(_ARCH_KEYS)}")
        for key, value in arch.items():
            if not _sizes_ok(value) or (key == "attention_hidden") != isinstance(value, int):
                raise bad(
                    f"architecture.{key}",
                    "a positive layer width" if key == "attention_hidden" else "a list of positive layer widths",
                )


def _check_finite(tensors: dict[str, torch.Tensor], path: Path) -> None:
    """Refuse NaN or infinite values in any floating tensor.

    Why every one: weights, optimiser moments, replay memory and cached TD targets are all
    finite in a healthy run, so a non-finite entry means a diverged or tampered file, whose
    policy would score 0.00 with a path length of nan instead of failing.
    """
    for name, t in tensors.items():
        if t.is_floating_point() and t.numel() and not bool(torch.isfinite(t).all()):
            bad = int((~torch.isfinite(t)).sum())
            raise CheckpointError(
                f"checkpoint {str(path)!r} holds {bad} NaN or infinite value(s) in tensor {name!r}; "
                "it is damaged or its training diverged: use another checkpoint"
            )


def prefixed(prefix: str, state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    return {f"{prefix}{k}": v for k, v in state.items()}


def unprefixed(prefix: str, tensors: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    return {k[len(prefix) :]: v for k, v in tensors.items() if k.startswith(prefix)}


def optimizer_to_tensors(opt: torch.optim.Optimizer, prefix: str) -> tuple[dict[str, torch.Tensor], dict]:
    """Split an optimiser state into tensors and a JSON-able remainder."""
    sd = opt.state_dict()
    tensors, plain = {}, {"param_groups": sd["param_groups"], "state": {}}
    for idx, st in sd["state"].items():
        plain["state"][str(idx)] = {}
        for key, val in st.items():
            if torch.is_tensor(val):
                tensors[f"{prefix}{idx}.{key}"] = val
            else:
                plain["state"][str(idx)][key] = val
    return tensors, plain


def optimizer_from_tensors(opt: torch.optim.Optimizer, prefix: str, tensors: dict, plain: dict) -> None:
    state: dict[int, dict] = {int(i): dict(v) for i, v in plain["state"].items()}
    for name, val in unprefixed(prefix, tensors).items():
        idx, key = name.split(".", 1)
        state.setdefault(int(idx), {})[key] = val
    opt.load_state_dict({"state": state, "param_groups": plain["param_groups"]})


def rng_to_json(rng: np.random.Generator) -> dict[str, Any]:
    return dict(rng.bit_generator.state)


def rng_from_json(state: dict) -> np.random.Generator:
    bg = getattr(np.random, state["bit_generator"])()
    bg.state = state
    return np.random.Generator(bg)


def resolve_model_path(name: str, model: str | Path | None) -> Path:
    """The checkpoint file for a policy: shipped weights, a run folder's best, or a file.

    A bare name that is no path but names packaged weights (``a2cmp_attention_dense``) means those.
    """
    if model is None:
        path = WEIGHTS_DIR / f"{name}.safetensors"
        if not path.is_file():
            raise CheckpointError(
                f"no shipped {name} weights in the package; "
                f"train with `crowdplan train {name}` and pass --model RUN_DIR"
            )
        return path
    p = Path(model)
    shipped = WEIGHTS_DIR / f"{model}.safetensors"
    if not p.exists() and p.name == str(model) and shipped.is_file():
        return shipped
    if p.is_dir():
        for cand in (
            p / "model.safetensors",
            p / "checkpoints" / "best.safetensors",
            p / "checkpoints" / "last.safetensors",
        ):
            if cand.is_file():
                return cand
        raise CheckpointError(f"run folder {str(p)!r} holds no checkpoint (checkpoints/best.safetensors)")
    return p
