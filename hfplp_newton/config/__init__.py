"""Typed configuration: dataclass defaults, TOML task files on top, ``key=value`` overrides last.

A task file (``configs/<task>.toml``) may name a parent with ``extends = "<task>"``; a table (such as
``env.rewards.weights``) extends the default table key by key. Every key is
checked against the dataclasses, so a typo fails with the key's full name and the keys that
would have been valid. The resolved configuration is saved with each run (``config.json``).
The dataclasses are in :mod:`.schema`, the loading in :mod:`.loading`; this package is their public API.
"""

from hfplp_newton.config.loading import (
    available_tasks,
    config_from_dict,
    config_to_dict,
    deep_update,
    load_task,
    parse_override,
)
from hfplp_newton.config.schema import (
    ActuatorCfg,
    CommandCfg,
    ConfigError,
    DAACCfg,
    DisturbanceCfg,
    DomainRandCfg,
    EnvCfg,
    ObsCfg,
    PropsCfg,
    RewardCfg,
    RobotCfg,
    SimCfg,
    TaskCfg,
    TerminationCfg,
    TerrainCfg,
    TrainCfg,
)

__all__ = [
    "ActuatorCfg",
    "CommandCfg",
    "ConfigError",
    "DAACCfg",
    "DisturbanceCfg",
    "DomainRandCfg",
    "EnvCfg",
    "ObsCfg",
    "PropsCfg",
    "RewardCfg",
    "RobotCfg",
    "SimCfg",
    "TaskCfg",
    "TerminationCfg",
    "TerrainCfg",
    "TrainCfg",
    "available_tasks",
    "config_from_dict",
    "config_to_dict",
    "deep_update",
    "load_task",
    "parse_override",
]
