"""Building policies by name, from shipped weights or a run folder / checkpoint."""

from __future__ import annotations

from pathlib import Path

from crowdplan.config import Config
from crowdplan.errors import CrowdplanError

POLICY_NAMES = ("orca", "dvl", "a2cmp", "a2cmp_attention", "straight")


def make_policy(name: str, cfg: Config, model: str | Path | None = None, mode: str = "greedy"):
    """A ready-to-act policy.

    Args:
        name: one of :data:`POLICY_NAMES`.
        cfg: configuration (ORCA settings for ``orca``; network settings come from the checkpoint).
        model: run folder or checkpoint file; the shipped weights when None.
        mode: ``greedy`` or ``sample`` (A2CMP only).
    """
    if name == "orca":
        from crowdplan.policies.orca import OrcaPolicy

        return OrcaPolicy(cfg.orca)
    if name == "straight":
        from crowdplan.policies.straight import StraightLinePolicy

        return StraightLinePolicy()
    if name in ("dvl", "a2cmp"):
        from crowdplan.training.checkpoint import load_policy

        return load_policy(name, model, mode=mode)
    if name == "a2cmp_attention":  # A2CMP with the attention trunk (any crowd size)
        from crowdplan.training.checkpoint import WEIGHTS_DIR, load_policy

        policy = load_policy("a2cmp", model or WEIGHTS_DIR / "a2cmp_attention.safetensors", mode=mode)
        policy.name = name
        return policy
    raise CrowdplanError(f"unknown policy {name!r}; choose one of {', '.join(POLICY_NAMES)}")
