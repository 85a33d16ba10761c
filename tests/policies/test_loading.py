"""Rebuilding trained policies from checkpoints: every shipped model loads, complete at construction."""

import json

import pytest

from crowdplan.cli.main import main
from crowdplan.policies.base import ActionValuePolicy, Policy
from crowdplan.policies.loading import load_policy
from crowdplan.policies.registry import make_policy
from crowdplan.training.checkpoint import WEIGHTS_DIR, load_checkpoint

SHIPPED = sorted(WEIGHTS_DIR.glob("*.safetensors"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_model_loads_with_its_stored_config_migrated(path):
    _, meta = load_checkpoint(path)
    policy = load_policy(meta["kind"], path, name=path.stem)
    assert isinstance(policy, Policy) and policy.name == path.stem and policy.crowd == "exact"
    assert policy.checkpoint_meta == meta
    assert isinstance(policy, ActionValuePolicy) == (meta["kind"] == "dvl")


def test_the_shipped_dvl_scores_as_before_the_options_were_removed(capsys):
    # `crowdplan evaluate --policy dvl --episodes 20 --json`, measured at commit bfa533e (before the removal).
    assert main(["evaluate", "--policy", "dvl", "--episodes", "20", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert (s["success_rate"], s["collision_rate"], s["timeout_rate"]) == (1.0, 0.0, 0.0)
    assert s["nav_time_s"] == pytest.approx(10.1375, abs=1e-9)
    assert s["mean_return"] == pytest.approx(0.3530949480590471, abs=1e-9)
    assert s["path_length_m"] == pytest.approx(9.8525, abs=1e-9)


def test_make_policy_sets_name_and_crowd_at_construction():
    policy = make_policy("a2cmp", make_cfg(), label="a2cmp_sampled", mode="sample", crowd="nearest")
    assert policy.name == "a2cmp_sampled" and policy.crowd == "nearest" and policy.mode == "sample"
    assert make_policy("sarl", make_cfg(invisible=True)).name == "sarl"
    with pytest.raises(ValueError, match="crowd"):
        load_policy("dvl", crowd="all")


def make_cfg(invisible=False):
    from crowdplan.config import load_config

    return load_config(overrides=["sim.robot_visible=false"] if invisible else [])
