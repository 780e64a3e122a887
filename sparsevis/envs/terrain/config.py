"""``env.terrain`` as typed data: a mapping turned into the schema's dataclasses once, and the
rules between fields that no field's rule can state.

The dataclasses (``sparsevis.schema.terrain``: one per kind, with its rules, its draws and
its worst case) are the Hydra schema too, so a composed config is checked there
(``checked(EnvConfig, ...)``); :func:`terrain_config` and :func:`kind_config` give the same
dataclasses, held to the same rules, from a plain mapping (a ``make_env`` dict, a config of
terrain levels, a test's dict) without OmegaConf, as every episode's draw goes through them.
:func:`validate_terrain_config` adds the schema's rules between fields
(``TerrainConfig.RELATIONS``): a worst case that fits the geom pool, and a ground plane that
reaches past the farthest goal by ``GROUND_CLEARANCE``.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Mapping, Sequence
from typing import Any

from sparsevis.schema import ConfigError, as_plain, check_rules
from sparsevis.schema.terrain import KINDS, TerrainConfig

from .spec import TERRAIN_KINDS

WHERE = "env.terrain"
"""Where the terrain config is mounted: the prefix of every key a message names."""

# The fallback of every missing key: the schema's defaults, equal to conf/terrain/paper.yaml
# (a test pins this).
DEFAULT_CONFIG: dict[str, Any] = dataclasses.asdict(TerrainConfig())
_SETTINGS = tuple(f.name for f in dataclasses.fields(TerrainConfig) if f.name not in KINDS)


def kind_schema(kind: str) -> type:
    """The dataclass of terrain ``kind``; ``ValueError`` listing the kinds for another name."""
    if kind not in KINDS:
        raise ValueError(f"unknown terrain kind {kind!r}; allowed kinds: {', '.join(TERRAIN_KINDS)}")
    return KINDS[kind]


def _known(block: Any, where: str, schema: type, allowed: Sequence[str]) -> dict[str, Any]:
    """``block`` as a plain dict; ``ConfigError`` for a key ``allowed`` lacks ("did you mean")."""
    block = as_plain(block)
    if not isinstance(block, Mapping):
        raise ConfigError(f"{where}={block!r} must be a mapping of {schema.__name__} keys")
    for key in block:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(f"{where}: unknown key {key!r}{hint}; allowed: {', '.join(sorted(allowed)) or 'none'}")
    return block


def _ruled(schema: type, values: dict[str, Any], where: str) -> dict[str, Any]:
    check_rules(schema, values, where)  # an inf or nan first (check_finite)
    return values


def kind_config(kind: str, block: Mapping | Any | None = None) -> Any:
    """Terrain ``kind``'s dataclass from its block (missing keys: the schema's defaults), held
    to its fields' rules; an instance of it is returned as it is."""
    schema = kind_schema(kind)
    if isinstance(block, schema):
        return block
    where = f"{WHERE}.{kind}"
    names = [f.name for f in dataclasses.fields(schema)]
    return schema(**_ruled(schema, _known({} if block is None else block, where, schema, names), where))


def settings(cfg: Mapping | TerrainConfig) -> dict[str, Any]:
    """The arena settings (``max_boxes`` ... ``goal_margin``) a terrain config gives (a
    ``TerrainConfig`` all of them), held to their fields' rules."""
    if isinstance(cfg, TerrainConfig):
        return {key: getattr(cfg, key) for key in _SETTINGS}
    cfg = as_plain(cfg)
    return _ruled(TerrainConfig, {key: cfg[key] for key in _SETTINGS if key in cfg}, WHERE)


def block_of(cfg: Mapping | TerrainConfig, kind: str) -> Any:
    """Terrain ``kind``'s dataclass in a whole terrain config (a mapping or a ``TerrainConfig``)."""
    return getattr(cfg, kind) if isinstance(cfg, TerrainConfig) else kind_config(kind, cfg.get(kind))


def terrain_config(cfg: Mapping | TerrainConfig) -> TerrainConfig:
    """A whole terrain config as the schema's dataclasses (unknown keys and values outside
    their fields' rules refused, naming the key, the value and what is allowed)."""
    if isinstance(cfg, TerrainConfig):
        return cfg
    cfg = _known(cfg, WHERE, TerrainConfig, (*_SETTINGS, *KINDS))
    return TerrainConfig(**settings(cfg), **{kind: block_of(cfg, kind) for kind in KINDS})


def max_boxes_needed(cfg: Mapping | TerrainConfig, kinds: Sequence[str] = TERRAIN_KINDS) -> dict[str, int]:
    """The worst-case number of boxes per kind for this config."""
    return {kind: block_of(cfg, kind).worst_case()[0] for kind in kinds}


def validate_terrain_config(cfg: Mapping | TerrainConfig) -> TerrainConfig:
    """A whole terrain config, typed (:func:`terrain_config`: the fields' rules), held to the
    rules between its fields too (``TerrainConfig.RELATIONS``: a worst case that fits
    ``max_boxes`` and a ground plane reaching ``GROUND_CLEARANCE`` past the farthest goal
    and as wide as the boxes); ``ValueError`` naming the key, value and limit."""
    typed = terrain_config(cfg)
    check_rules(TerrainConfig, dataclasses.asdict(typed), WHERE)
    return typed
