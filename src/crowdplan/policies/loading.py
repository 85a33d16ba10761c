"""Rebuilding trained DVL and A2CMP policies from checkpoints (weights only).

The policies layer owns its networks: the trainers build value networks here too,
and reading a checkpoint file is left to :mod:`crowdplan.training.checkpoint`,
which is pure I/O and knows nothing of policies.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from crowdplan.config import DVLConfig
from crowdplan.envs.actions import ActionSet
from crowdplan.policies.mlp import MLP


def build_value_net(dc: DVLConfig, input_dim: int, rng: np.random.Generator, architecture: dict | None = None):
    """DVL's value network: CADRL's MLP over a fixed crowd, or SARL's attention network over any crowd."""
    if dc.value_net == "attention":
        from crowdplan.policies.attention_value import AttentionValue

        sizes: dict[str, Any] = {"value_sizes": tuple(dc.hidden_sizes)}
        sizes.update({k: tuple(v) for k, v in (architecture or {}).items()})  # a checkpoint's sizes win
        return AttentionValue(rng, **sizes)
    if dc.ensemble > 1:  # SARL's attention value above is always one network
        from crowdplan.policies.ensemble_value import EnsembleMLP

        return EnsembleMLP(input_dim, dc.hidden_sizes, dc.ensemble, rng)
    return MLP(input_dim, dc.hidden_sizes, rng)


def load_policy(
    kind: str, model: str | Path | None = None, mode: str = "greedy", name: str | None = None, crowd: str = "exact"
):
    """A trained DVL (``kind="dvl"``) or A2CMP (``"a2cmp"``) policy, complete and ready to act.

    Args:
        kind: the checkpoint's kind.
        model: run folder, checkpoint file or name of shipped weights; the shipped ``kind`` weights when None.
        mode: ``greedy`` or ``sample`` (A2CMP).
        name: the policy's name in results (``kind`` by default).
        crowd: ``exact``, or ``nearest`` to let a fixed-input network read the nearest humans of a larger crowd.
    """
    from crowdplan.config import ConfigError
    from crowdplan.config.legacy import config_from_stored_toml
    from crowdplan.training.checkpoint import CheckpointError, load_checkpoint, resolve_model_path, unprefixed

    path = resolve_model_path(kind, model)
    tensors, meta = load_checkpoint(path, kind=kind)
    try:
        cfg = config_from_stored_toml(meta["config_toml"], f"checkpoint {str(path)!r}")
    except (KeyError, ConfigError, ValueError) as err:
        raise CheckpointError(f"checkpoint {str(path)!r} carries an unusable config: {err}") from None
    actions = ActionSet(cfg.actions, cfg.sim)
    try:
        if kind == "dvl":
            from crowdplan.policies.dvl import DVLPolicy

            # The member count is in the weights (stacked (K, in, out) layers); older checkpoints hold one MLP.
            first = tensors.get("model.layer0.weight")
            members = int(first.shape[0]) if first is not None and first.dim() == 3 else 1
            dc = dataclasses.replace(cfg.dvl, ensemble=members)
            net = build_value_net(dc, meta["input_dim"], np.random.default_rng(0), meta.get("architecture"))
            net.load_state_dict({k: v.numpy() for k, v in unprefixed("model.", tensors).items()})
            value = DVLPolicy(
                net,
                actions,
                cfg.reward,
                cfg.sim,
                cfg.dvl.heading_feature,
                cfg.dvl.action_frame,
                cfg.dvl.slot_order,
                cfg.dvl.mirrored_decisions,
                name=name or kind,
                crowd=crowd,
                checkpoint_meta=meta,
            )
            return _map_aware(value) if cfg.dvl.map_aware else value
        from crowdplan.policies.a2cmp import A2CMPPolicy
        from crowdplan.policies.networks import build_network

        net = build_network(
            meta.get("encoder") or "mlp",
            meta["input_dim"],
            actions.n,
            tuple(meta["hidden_sizes"]),
            meta.get("architecture"),
        )
        net.load_state_dict(unprefixed("model.", tensors))
        policy = A2CMPPolicy(
            net.eval(), actions, cfg.a2cmp.frame, mode=mode, name=name or kind, crowd=crowd, checkpoint_meta=meta
        )
        policy = policy.freeze()
        return _map_aware(policy) if cfg.a2cmp.map_aware else policy
    except (KeyError, RuntimeError) as err:
        raise CheckpointError(
            f"checkpoint {str(path)!r} does not match the {kind} network: {str(err).splitlines()[0]}"
        ) from None


def _map_aware(policy):
    """A model trained through MapAware must act through it too."""
    from crowdplan.policies.map_aware import MapAware

    return MapAware(policy)
