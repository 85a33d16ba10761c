"""A2CMP checkpoints: what a run folder's ``best`` and ``last`` files hold, and resuming from ``last``.

Kept apart from the trainer (:mod:`crowdplan.training.a2cmp`) so that Algorithm 3 reads on its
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
    from crowdplan.training.a2cmp import A2CMPTrainer


def save_state(trainer: A2CMPTrainer, which: str) -> None:
    """Write ``checkpoints/<which>.safetensors``: the weights (``best``), plus all that resuming needs (``last``)."""
    tensors = ckpt.prefixed("model.", trainer.learner.state_dict())
    meta: dict[str, Any] = {
        "kind": "a2cmp",
        "input_dim": trainer.learner.input_dim,
        "hidden_sizes": list(trainer.learner.hidden_sizes),
        "encoder": trainer.ac.encoder,
        "architecture": trainer.learner.architecture(),  # None for Table 1's MLP
        "config_toml": to_toml(trainer.cfg),
        "episode": trainer.episode,
        "stage": trainer.stage,
        "best_validation": trainer.best,
        "seed": trainer.cfg.seed,
        "il_summary": trainer.il_summary,
    }
    if which == "last":
        opt_t, opt_plain = ckpt.optimizer_to_tensors(trainer.optimizer, "optim.")
        tensors.update(ckpt.prefixed("behaviour.", trainer.behaviour.state_dict()))
        tensors.update(opt_t)
        tensors.update(
            {f"memory.{k}": torch.from_numpy(np.ascontiguousarray(v)) for k, v in trainer.memory.state_arrays().items()}
        )
        tensors["torch_rng"] = torch.get_rng_state()
        meta.update({"optimizer": opt_plain, "rng": ckpt.rng_to_json(trainer.rng), "elapsed_s": trainer.elapsed_s})
    ckpt.save_checkpoint(trainer.run_dir / "checkpoints" / f"{which}.safetensors", tensors, meta)


def load_state(trainer: A2CMPTrainer, path: Path) -> None:
    """Restore a ``last`` checkpoint: networks, optimiser, memory, random states and progress."""
    tensors, meta = ckpt.load_checkpoint(path, kind="a2cmp")
    trainer.learner.load_state_dict(ckpt.unprefixed("model.", tensors))
    trainer.behaviour.load_state_dict(ckpt.unprefixed("behaviour.", tensors))
    ckpt.optimizer_from_tensors(trainer.optimizer, "optim.", tensors, meta["optimizer"])
    trainer.memory.load_arrays({k: v.numpy() for k, v in ckpt.unprefixed("memory.", tensors).items()})
    torch.set_rng_state(tensors["torch_rng"])
    trainer.rng = ckpt.rng_from_json(meta["rng"])
    trainer.episode, trainer.stage, trainer.best = meta["episode"], meta["stage"], meta["best_validation"]
    trainer.elapsed_s, trainer.il_summary = meta.get("elapsed_s", 0.0), meta.get("il_summary")
