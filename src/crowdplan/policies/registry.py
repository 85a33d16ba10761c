"""Building policies by name, from shipped weights or a run folder / checkpoint."""

from __future__ import annotations

from pathlib import Path

from crowdplan.config import Config
from crowdplan.errors import CrowdplanError

POLICY_NAMES = ("orca", "dvl", "sarl", "a2cmp", "a2cmp_attention", "straight")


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

        return _check_kinematics(load_policy(name, model, mode=mode), cfg, model)
    if name == "sarl":  # deep V-learning with SARL's attention value network
        from crowdplan.training.checkpoint import load_policy

        if model is None:
            raise CrowdplanError(
                "no SARL weights ship yet; train them with `crowdplan train dvl --set dvl.value_net=attention` "
                "and pass --model RUN_DIR"
            )
        policy = load_policy("dvl", model, mode=mode)
        if not policy.crowd_size_free:
            raise CrowdplanError(f"model {str(model)!r} is a DVL with an MLP value; use --policy dvl for it")
        policy.name = name
        return _check_kinematics(policy, cfg, model)
    if name == "a2cmp_attention":  # A2CMP with the attention trunk (any crowd size)
        from crowdplan.training.checkpoint import WEIGHTS_DIR, load_policy

        policy = load_policy("a2cmp", model or WEIGHTS_DIR / "a2cmp_attention.safetensors", mode=mode)
        policy.name = name
        return _check_kinematics(policy, cfg, model)
    raise CrowdplanError(f"unknown policy {name!r}; choose one of {', '.join(POLICY_NAMES)}")


def _check_kinematics(policy, cfg: Config, model):
    """A model's discrete actions only make sense for the kinematics it was trained with."""
    kind = policy.actions.kinematics
    if kind != cfg.sim.kinematics:
        flag = "--unicycle" if kind == "unicycle" else "no --unicycle"
        raise CrowdplanError(
            f"model {str(model or 'shipped')!r} was trained for a {kind} robot but the scene's robot is "
            f"{cfg.sim.kinematics}; evaluate it with {flag} (sim.kinematics={kind})"
        )
    return policy
