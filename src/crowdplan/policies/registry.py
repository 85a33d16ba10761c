"""Building policies by name, from shipped weights or a run folder / checkpoint."""

from __future__ import annotations

from pathlib import Path

from crowdplan.config import Config
from crowdplan.errors import CrowdplanError

POLICY_NAMES = ("orca", "dvl", "sarl", "sarl_robust", "a2cmp", "a2cmp_attention", "a2cmp_robust", "straight")


def make_policy(
    name: str,
    cfg: Config,
    model: str | Path | None = None,
    mode: str = "greedy",
    label: str | None = None,
    crowd: str = "exact",
    shield: bool = False,
):
    """A ready-to-act policy.

    Args:
        name: one of :data:`POLICY_NAMES`.
        cfg: configuration (ORCA settings for ``orca``; network settings come from the checkpoint).
        model: run folder or checkpoint file; the shipped weights when None.
        mode: ``greedy`` or ``sample`` (A2CMP and SB3 models).
        label: the learned policy's name in results (``name`` by default).
        crowd: ``nearest`` lets a fixed-input DVL or A2CMP read the nearest humans of a larger crowd.
        shield: behind the safety shield (:class:`~crowdplan.policies.shield.Shielded`;
            A2CMP, DVL and SARL models, else a one-line error).

    ``module:factory``, ``path/to/file.py:factory`` and ``sb3:model.zip`` load plug-ins
    (:mod:`crowdplan.policies.plugins`).
    """
    policy = _build(name, cfg, model, mode, label, crowd)
    if shield:
        from crowdplan.policies.shield import Shielded

        return Shielded(policy)
    return policy


def _build(name: str, cfg: Config, model: str | Path | None, mode: str, label: str | None, crowd: str):
    from crowdplan.policies.plugins import is_plugin, load_plugin

    if is_plugin(name):
        return load_plugin(name, cfg, model, mode)
    if name == "orca":
        from crowdplan.policies.orca import OrcaPolicy

        return OrcaPolicy(cfg.orca)
    if name == "straight":
        from crowdplan.policies.straight import StraightLinePolicy

        return StraightLinePolicy()
    if name in ("dvl", "sarl", "sarl_robust", "a2cmp", "a2cmp_attention", "a2cmp_robust"):
        from crowdplan.policies.loading import load_policy

        kind = "dvl" if name in ("dvl", "sarl", "sarl_robust") else "a2cmp"
        where = model if model is not None else shipped_weights(name, cfg)
        policy = load_policy(kind, where, mode=mode, name=label or name, crowd=crowd)
        if name.startswith("sarl") and not policy.crowd_size_free:
            raise CrowdplanError(f"model {str(model)!r} is a DVL with an MLP value; use --policy dvl for it")
        return _check_kinematics(policy, cfg, model)
    raise CrowdplanError(
        f"unknown policy {name!r}; choose one of {', '.join(POLICY_NAMES)}, "
        "or a plug-in module:factory or sb3:model.zip"
    )


def shipped_weights(name: str, cfg: Config) -> Path:
    """The packaged weights of a policy for the scene's kinematics (``<name>_unicycle`` for a unicycle)."""
    from crowdplan.training.checkpoint import WEIGHTS_DIR

    file = name + ("_unicycle" if cfg.sim.kinematics == "unicycle" else "")
    path = WEIGHTS_DIR / f"{file}.safetensors"
    if not path.is_file():
        how = {
            "sarl": "crowdplan train dvl --set dvl.value_net=attention",
            "a2cmp_attention": "crowdplan train a2cmp --set a2cmp.encoder=attention",
            "a2cmp_robust": "crowdplan train a2cmp --config robust",
            "sarl_robust": "crowdplan train dvl --config robust_sarl",
        }.get(name, f"crowdplan train {name}")
        robot = " --unicycle" if cfg.sim.kinematics == "unicycle" else ""
        raise CrowdplanError(
            f"no shipped {name} weights for a {cfg.sim.kinematics} robot; train them with `{how}{robot}` "
            "and pass --model RUN_DIR"
        )
    return path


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
