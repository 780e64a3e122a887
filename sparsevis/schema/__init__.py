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

import difflib
from typing import Any, Mapping

from omegaconf import Container, OmegaConf
from omegaconf.errors import ConfigKeyError, OmegaConfBaseException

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
from .rules import Relation, Rule, check_finite, check_rules, is_multiple, ruled
from .scenario import FigureConfig, ScenarioConfig, StudyConfig
from .sensor import SensorConfig
from .terrain import TerrainConfig
from .train import CollectorConfig, LoggerConfig, RayCollectorConfig, TrainConfig
from .transforms import AblationConfig, ClipConfig, NoiseConfig, TransformsConfig

__all__ = [
    "ConfigError",
    "register_configs",
    "checked",
    "structured",
    "typed",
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


class ConfigError(ValueError):
    """A config that does not fit its schema: unknown or missing key, wrong type."""


_NO_VALUE = object()


def _value_at(cfg: Any, dotted: str) -> Any:
    node = cfg
    for part in str(dotted).split("."):
        if isinstance(node, Mapping) and part in node:
            node = node[part]
        elif isinstance(node, (list, tuple)) and part.strip("[]").isdigit() and int(part.strip("[]")) < len(node):
            node = node[int(part.strip("[]"))]
        else:
            return _NO_VALUE
    return node


def _describe(err: OmegaConfBaseException, cfg: Any, where: str) -> str:
    """``<where>.<key>=<value>: <OmegaConf's message>`` (its first line)."""
    key = getattr(err, "full_key", None) or getattr(err, "key", None) or ""
    path = f"{where}.{key}" if where and key else (where or str(key))
    value = _value_at(cfg, key) if key else _NO_VALUE
    first = str(err).splitlines()[0] if str(err) else type(err).__name__
    parent = getattr(err, "parent_node", None)
    if isinstance(err, ConfigKeyError) and parent is not None:  # an unknown key: what is allowed
        allowed = sorted(str(k) for k in parent.keys())
        close = difflib.get_close_matches(str(err.key), allowed, n=1)
        first += (f" (did you mean {close[0]!r}?)" if close else "") + f"; allowed: {', '.join(allowed)}"
    return f"{path}: {first}" if value is _NO_VALUE else f"{path}={value!r}: {first}"


def structured(schema: type, cfg: Mapping | None, where: str = "", *more: Mapping):
    """``cfg`` (then each of ``more``) merged over ``schema`` as an OmegaConf node; ``ConfigError``
    naming the key (``where`` + its dotted path), its value and what the schema allows. An inf or
    nan is refused as given (``check_finite``), before a typed field converts it (a ``str`` key's
    to ``"inf"``) or refuses it for its type."""
    node = OmegaConf.structured(schema)
    for layer in (cfg, *more):
        check_finite(OmegaConf.to_container(layer) if isinstance(layer, Container) else layer, where)
        try:
            node = OmegaConf.merge(node, layer if layer is not None else {})
        except OmegaConfBaseException as err:
            raise ConfigError(_describe(err, layer, where)) from None
    missing = sorted(OmegaConf.missing_keys(node))
    if missing:
        prefix = f"{where}." if where else ""
        raise ConfigError(
            f"config key {prefix}{missing[0]!s} is missing (it has no default here); "
            f"missing: {[prefix + m for m in missing]}"
        )
    return node


def checked(schema: type, cfg: Mapping | None, where: str = "", *more: Mapping) -> Any:
    """``cfg`` (then ``more``) merged over ``schema`` as plain python containers (see
    :func:`structured`), every value within its field's rule (``rules.py``)."""
    plain = OmegaConf.to_container(structured(schema, cfg, where, *more), resolve=True)
    check_rules(schema, plain, where)
    return plain


def typed(schema: type, cfg: Mapping | None, where: str = "", *more: Mapping) -> Any:
    """``cfg`` (then ``more``) merged over ``schema`` as the schema's dataclasses
    (``OmegaConf.to_object``; see :func:`structured`): what a component that takes its typed
    config is given), every value within its field's rule."""
    node = structured(schema, cfg, where, *more)
    check_rules(schema, OmegaConf.to_container(node, resolve=True), where)
    return OmegaConf.to_object(node)


def policy_schema(policy: Mapping) -> type:
    """The schema of a ``policy`` node: ``kind`` names evaluation's sources, else a network."""
    kind = policy.get("kind") if isinstance(policy, Mapping) else None
    return {"checkpoint": CheckpointPolicyConfig, "scripted": ScriptedPolicyConfig}.get(kind, NetworkPolicyConfig)


def check_policy(policy: Any) -> Any:
    """``policy`` checked against its option's schema (``policy_schema``), as plain containers."""
    if not isinstance(policy, Mapping):
        return policy
    return checked(policy_schema(policy), policy, "policy")
