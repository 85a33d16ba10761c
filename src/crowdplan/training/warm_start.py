"""A2CMP warm start (``a2cmp.init_from``): RL begins from a trained A2CMP's weights, with no imitation.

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
    from crowdplan.config.legacy import config_from_stored_toml

    try:
        learner.load_state_dict(src.net.state_dict())
    except RuntimeError as err:
        raise CrowdplanError(
            f"a2cmp.init_from={init_from!r}: {str(err).splitlines()[0]}; use a start with the same attention sizes"
        ) from None
    behaviour.load_state_dict(learner.state_dict())
    meta = src.checkpoint_meta
    assert meta is not None, "warm_start_source loads the start from its checkpoint"
    return {
        "warm_start": str(init_from),
        "source_episode": meta.get("episode"),
        "source_humans": config_from_stored_toml(meta["config_toml"]).sim.n_humans,
        "source_validation": meta.get("best_validation"),
    }
