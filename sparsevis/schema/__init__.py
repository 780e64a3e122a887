"""Typed schemas of the Hydra config groups of ``conf/``, registered with Hydra's ConfigStore.

The YAML files stay the single source of every default: each names its schema first in its
defaults list (``defaults: [env_schema, ...]``), Hydra 1.3's structured-config-schema
pattern, so an unknown key, a missing value or a wrong type fails at composition with
Hydra's / OmegaConf's own message. The schemas hold no defaults but the values that configs
saved before a key existed must get (identical to the YAML; tests pin them equal).

``register_configs()`` must run before any composition: ``sparsevis.config`` calls it when it
is imported (``compose()``, ``train``, ``evaluate`` and ``demo`` import it first).
``checked(schema, cfg, where)`` applies a schema to a plain mapping (a saved config, a
``make_env`` dict): merged over the schema, a plain dict comes back, or a ``ConfigError``
naming the key, the value and what the schema allows. A field's range or choices are declared
beside it (``ruled(gt=0)``, ``rules.py``) and checked there too, and so are the relations
between fields a schema declares in its ``RELATIONS`` (``Relation``: the keys it reads, a
predicate, a message naming them). ``typed`` gives the schema's
dataclasses instead, for the components that take their typed config (``LocomotionTask``).

One file per group: ``env`` (with ``robot``, ``sensor``, ``terrain``), ``algo``, ``policy``,
``transforms``, ``curriculum`` (with its stages), ``scenario`` (and studies), and the primary
configs ``train`` and ``evaluate`` (and ``make_env``).
"""

from __future__ import annotations

from typing import Any, Mapping

from .algo import PPOConfig
from .curriculum import CommandConfig, CurriculumConfig, StageConfig
from .env import (
    TERRAIN_LEVELS_SCHEMAS,
    EnvConfig,
    InitNoiseConfig,
    LeggedGymLevelsConfig,
    ProgressLevelsConfig,
    RewardConfig,
    RunawayConfig,
    TaskConfig,
    TerminationConfig,
)
from .evaluate import EvaluateConfig, MakeEnvConfig, PlotOptions, VideoOptions
from .policy import CheckpointPolicyConfig, NetworkPolicyConfig, ScriptedPolicyConfig
from .robot import RobotConfig
from .rules import (  # noqa: F401 - the schema API
    ConfigError,
    Relation,
    Rule,
    as_plain,
    check_finite,
    check_rules,
    checked,
    is_multiple,
    retyped,
    ruled,
    structured,
    typed,
)
from .scenario import FigureConfig, ScenarioConfig, StudyConfig
from .sensor import SensorConfig
from .terrain import TerrainConfig
from .train import CollectorConfig, LoggerConfig, RayCollectorConfig, TrainConfig
from .transforms import AblationConfig, ClipConfig, NoiseConfig, TransformsConfig

__all__ = [
    "ConfigError",
    "as_plain",
    "register_configs",
    "checked",
    "structured",
    "typed",
    "retyped",
    "SCHEMAS",
    "PRIMARY_SCHEMAS",
    "Rule",
    "Relation",
    "is_multiple",
    "ruled",
    "check_rules",
    "check_finite",
    "check_policy",
    "policy_schema",
    "TERRAIN_LEVELS_SCHEMAS",
    "LeggedGymLevelsConfig",
    "ProgressLevelsConfig",
    "PPOConfig",
    "CommandConfig",
    "CurriculumConfig",
    "StageConfig",
    "EnvConfig",
    "InitNoiseConfig",
    "RewardConfig",
    "RunawayConfig",
    "TaskConfig",
    "TerminationConfig",
    "EvaluateConfig",
    "MakeEnvConfig",
    "PlotOptions",
    "VideoOptions",
    "CheckpointPolicyConfig",
    "NetworkPolicyConfig",
    "ScriptedPolicyConfig",
    "RobotConfig",
    "FigureConfig",
    "ScenarioConfig",
    "StudyConfig",
    "SensorConfig",
    "TerrainConfig",
    "CollectorConfig",
    "LoggerConfig",
    "RayCollectorConfig",
    "TrainConfig",
    "AblationConfig",
    "ClipConfig",
    "NoiseConfig",
    "TransformsConfig",
]

#: (group, name, schema) of every ConfigStore entry; group None: a primary config's schema.
#: robot, sensor, terrain and curriculum stages have no entry of their own: only ever mounted
#: inside env / curriculum, they are typed there (EnvConfig.robot, CurriculumConfig.stages),
#: and their YAML files stay plain mappings that components and tests load as they are.
SCHEMAS: tuple[tuple[str | None, str, type], ...] = (
    (None, "train_schema", TrainConfig),
    (None, "evaluate_schema", EvaluateConfig),
    (None, "make_env_schema", MakeEnvConfig),
    ("env", "env_schema", EnvConfig),
    ("algo", "ppo_schema", PPOConfig),
    ("policy", "network_schema", NetworkPolicyConfig),
    ("policy", "checkpoint_schema", CheckpointPolicyConfig),
    ("policy", "scripted_schema", ScriptedPolicyConfig),
    ("transforms", "transforms_schema", TransformsConfig),
    ("curriculum", "curriculum_schema", CurriculumConfig),
    ("scenario", "scenario_schema", ScenarioConfig),
    ("study", "study_schema", StudyConfig),
)

#: The schema of each primary config of ``conf/`` (``sparsevis.config.compose`` checks them).
PRIMARY_SCHEMAS: dict[str, type] = {"train": TrainConfig, "evaluate": EvaluateConfig, "make_env": MakeEnvConfig}

_registered = False


def register_configs() -> None:
    """Store every schema in Hydra's ConfigStore (once per process; idempotent)."""
    global _registered
    if _registered:
        return
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    for group, name, node in SCHEMAS:
        cs.store(group=group, name=name, node=node)
    _registered = True


def policy_schema(policy: Mapping) -> type:
    """The schema of a ``policy`` node: ``kind`` names evaluation's sources, else a network."""
    kind = policy.get("kind") if isinstance(policy, Mapping) else None
    return {"checkpoint": CheckpointPolicyConfig, "scripted": ScriptedPolicyConfig}.get(kind, NetworkPolicyConfig)


def check_policy(policy: Any) -> Any:
    """``policy`` checked against its option's schema (``policy_schema``), as plain containers."""
    if not isinstance(policy, Mapping):
        return policy
    return checked(policy_schema(policy), policy, "policy")
