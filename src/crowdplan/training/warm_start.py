"""Warm starts (``a2cmp.init_from``, ``dvl.init_from``): RL begins from a trained model's weights, with no imitation.

Curriculum for dense crowds: the attention trunk reads any number of humans, so a model
trained on a sparse crowd is a sound start in a denser one; Table 1's MLP needs the same
input size.
"""

from __future__ import annotations

from torch import nn

from crowdplan.config import Config
from crowdplan.envs.actions import ActionSet
from crowdplan.errors import CrowdplanError
from crowdplan.policies.a2cmp import A2CMPPolicy
from crowdplan.policies.features import value_input_dim
from crowdplan.policies.mlp import NumpyRegressor
from crowdplan.types import joint_state_dim


def warm_start_source(cfg: Config) -> A2CMPPolicy:
    """The trained A2CMP named by ``a2cmp.init_from``, checked to be this run's network."""
    from crowdplan.policies.loading import load_policy

    ac = cfg.a2cmp
    src = load_policy("a2cmp", ac.init_from)
    meta, actions = src.checkpoint_meta, ActionSet(cfg.actions, cfg.sim)
    same = (
        (meta.get("encoder") or "mlp") == ac.encoder
        and tuple(meta["hidden_sizes"]) == tuple(ac.hidden_sizes)
        and src.actions.n == actions.n
        and src.actions.kinematics == actions.kinematics
        and (ac.encoder == "attention" or meta["input_dim"] == joint_state_dim(cfg.sim.n_humans))
    )
    if not same:
        raise CrowdplanError(
            f"a2cmp.init_from={ac.init_from!r} is a different network from this run's; train the warm start "
            "with the same a2cmp.encoder, a2cmp.hidden_sizes, actions and kinematics"
        )
    return src


def copy_warm_start(src: A2CMPPolicy, learner: nn.Module, behaviour: nn.Module, init_from: str) -> dict:
    """Copy the start's weights into both networks; returns the run's record of where it started."""

    try:
        learner.load_state_dict(src.net.state_dict())
    except RuntimeError as err:
        raise CrowdplanError(
            f"a2cmp.init_from={init_from!r}: {str(err).splitlines()[0]}; use a start with the same attention sizes"
        ) from None
    behaviour.load_state_dict(learner.state_dict())
    return start_record(src.checkpoint_meta, init_from)


def start_record(meta: dict | None, init_from: str) -> dict:
    """The run's record of where a warm start came from (its checkpoint's episode, crowd and validation)."""
    from crowdplan.config.legacy import config_from_stored_toml

    assert meta is not None, "a warm start is loaded from its checkpoint"
    return {
        "warm_start": str(init_from),
        "source_episode": meta.get("episode"),
        "source_humans": config_from_stored_toml(meta["config_toml"]).sim.n_humans,
        "source_validation": meta.get("best_validation"),
    }


def dvl_start(cfg: Config):
    """The trained DVL or SARL named by ``dvl.init_from``, checked to read this run's features and actions.

    A value is only meaningful to the lookahead it was trained with, so the start must match, except
    that ``dvl.heading_feature`` may differ: the input has the same size, and without it the heading reads 0.
    """
    from crowdplan.config.legacy import config_from_stored_toml
    from crowdplan.policies.loading import load_policy

    dc = cfg.dvl
    src = load_policy("dvl", dc.init_from)
    meta = src.checkpoint_meta
    theirs, actions = config_from_stored_toml(meta["config_toml"]).dvl, ActionSet(cfg.actions, cfg.sim)
    mlp = (meta["input_dim"], getattr(src.value_net, "members", 1)) == (value_input_dim(cfg.sim.n_humans), dc.ensemble)
    same = (
        (meta.get("value_net") or "mlp") == dc.value_net
        and tuple(meta["hidden_sizes"]) == tuple(dc.hidden_sizes)
        and (dc.value_net == "attention" or mlp)
        and theirs.action_frame == dc.action_frame
        and (src.actions.n, src.actions.kinematics) == (actions.n, actions.kinematics)
    )
    if not same:
        raise CrowdplanError(
            f"dvl.init_from={dc.init_from!r} is a different network from this run's; train the warm start with "
            "the same dvl.value_net, dvl.hidden_sizes, dvl.ensemble, features, actions and kinematics"
        )
    return src


def copy_dvl_start(src, model: NumpyRegressor, target: NumpyRegressor, init_from: str) -> dict:
    """Copy the start's weights into the value network and its target; returns the run's record of the start."""
    model.load_state_dict(src.value_net.state_dict())
    target.copy_from(model)
    return start_record(src.checkpoint_meta, init_from)
