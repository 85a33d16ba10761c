"""DVL checkpoints: what a run folder's ``best`` and ``last`` files hold, and resuming from ``last``.

Kept apart from the trainer (:mod:`crowdplan.training.dvl`) so that Algorithm 1 reads on its
own; resume is bit-identical (tests/training/test_trainers.py).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from crowdplan.config.loader import to_toml
from crowdplan.training import checkpoint as ckpt

if TYPE_CHECKING:
    from crowdplan.training.dvl import DVLTrainer


def _tensors(arrays: dict, prefix: str) -> dict:
    return {f"{prefix}{k}": torch.from_numpy(np.ascontiguousarray(v)) for k, v in arrays.items()}


def save_state(trainer: DVLTrainer, which: str) -> None:
    """Write ``checkpoints/<which>.safetensors``: the weights (``best``), plus all that resuming needs (``last``)."""
    t = trainer
    tensors = _tensors(t.model.state_dict(), "model.")
    meta: dict[str, Any] = {
        "kind": "dvl",
        "input_dim": t.model.input_dim,
        "hidden_sizes": list(t.model.hidden_sizes),
        "value_net": t.dc.value_net,
        "ensemble": t.model.members,
        **({"architecture": arch} if (arch := t.model.architecture()) is not None else {}),
        "config_toml": to_toml(t.cfg),
        "episode": t.episode,
        "stage": t.stage,
        "best_validation": t.best,
        "seed": t.cfg.seed,
    }
    if which == "last":
        tensors.update(_tensors(t.target.state_dict(), "target."))
        tensors.update(_tensors(t.model.optimizer_state(), "optim."))
        tensors.update(_tensors(t.memory.state_arrays(), "memory."))
        if t.next_values is not None:  # in memory order, so a resumed run reuses the same values
            order = t.memory.state_order()
            tensors["next_values"] = torch.from_numpy(np.ascontiguousarray(t.next_values[:, order]))
        meta.update({"rng": ckpt.rng_to_json(t.rng), "elapsed_s": t.elapsed_s, "il_summary": t.il_summary})
    ckpt.save_checkpoint(t.run_dir / "checkpoints" / f"{which}.safetensors", tensors, meta)


def load_state(trainer: DVLTrainer, path: Path) -> None:
    """Restore everything :func:`save_state` wrote to a ``last`` checkpoint."""
    t = trainer
    tensors, meta = ckpt.load_checkpoint(path, kind="dvl")

    def a(prefix: str) -> dict:
        return {k: v.numpy() for k, v in ckpt.unprefixed(prefix, tensors).items()}

    t.model.load_state_dict(a("model."), a("optim."))
    t.target.load_state_dict(a("target."))
    t.memory.load_arrays(a("memory."))
    t.next_values = None
    v = tensors["next_values"].numpy() if "next_values" in tensors else None
    if v is not None and v.shape[1] == len(t.memory):  # slots 0..size-1 after load_arrays, oldest first
        t.next_values = np.zeros((v.shape[0], t.memory.capacity), dtype=np.float32)
        t.next_values[:, : v.shape[1]] = v
    t.rng = ckpt.rng_from_json(meta["rng"])
    t.episode, t.stage, t.best = meta["episode"], meta["stage"], meta["best_validation"]
    t.elapsed_s = meta.get("elapsed_s", 0.0)
    t.il_summary = meta.get("il_summary")
