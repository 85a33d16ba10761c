"""Typed, validated configuration: frozen dataclasses with crowdplan's defaults; presets by name (``paper``)."""

from crowdplan.config.loader import (
    ConfigError,
    apply_overrides,
    config_from_dict,
    config_to_dict,
    load_config,
    save_config,
)
from crowdplan.config.schema import (
    A2CMPConfig,
    ActionConfig,
    Config,
    DVLConfig,
    EvalConfig,
    OrcaConfig,
    RewardConfig,
    SimConfig,
)
from crowdplan.config.world import WorldConfig

__all__ = [
    "A2CMPConfig",
    "ActionConfig",
    "Config",
    "ConfigError",
    "DVLConfig",
    "EvalConfig",
    "OrcaConfig",
    "RewardConfig",
    "SimConfig",
    "WorldConfig",
    "apply_overrides",
    "config_from_dict",
    "config_to_dict",
    "load_config",
    "save_config",
]
