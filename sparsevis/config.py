"""Where the Hydra configs live and how code composes them.

The configs are the top-level ``conf/`` folder of the repository, installed as the package
``sparsevis.conf`` (see pyproject.toml), so ``pkg://sparsevis.conf`` and ``config_dir()``
resolve from editable and regular installs alike. The YAML files are the single source of
truth for every default; each names its typed schema (``sparsevis/schema/``) in its defaults
list, so unknown keys, missing values and wrong types fail at composition, and
``check_finite`` refuses an inf or nan anywhere in a config. Importing this module registers
the schemas with Hydra's ConfigStore (every composition, ``@hydra.main`` included, comes after).
"""

from __future__ import annotations

import math
import numbers
from importlib import resources
from typing import Any, Iterable, Mapping

from omegaconf import Container, DictConfig, OmegaConf

from sparsevis.schema import register_configs

CONFIG_PACKAGE = "sparsevis.conf"

register_configs()  # before any composition: train, evaluate and demo import this module first


def config_dir() -> str:
    """Absolute path of the installed config folder."""
    return str(resources.files(CONFIG_PACKAGE))


def compose(config_name: str, overrides: Iterable[str] = ()) -> DictConfig:
    """Compose a primary config of ``conf/`` with Hydra command-line style overrides.

    Hydra refuses unknown keys and wrong types (``ConfigCompositionException``); a value the
    composition leaves missing (``???``) raises ``sparsevis.schema.ConfigError`` here.
    """
    from hydra import compose as hydra_compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    register_configs()
    if GlobalHydra.instance().is_initialized():  # inside a @hydra.main app
        cfg = hydra_compose(config_name=config_name, overrides=list(overrides))
    else:
        with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
            cfg = hydra_compose(config_name=config_name, overrides=list(overrides))
    check_config_schema(config_name, cfg)
    return cfg


def check_config_schema(config_name: str, cfg: Any) -> None:
    """Raise ``ConfigError`` (a ``ValueError``) naming the first key of a composed primary
    config that its schema refuses, and ``ValueError`` for an inf or nan (``check_finite``).

    Composition already refuses unknown keys and wrong types of the YAML files and of plain
    overrides; this catches what it lets through: a ``+key=value`` override of a key the schema
    does not have (Hydra adds it), a value left missing (``???``) and non-finite numbers.
    """
    from sparsevis.schema import PRIMARY_SCHEMAS, check_policy, checked

    plain = to_container(cfg) if isinstance(cfg, DictConfig) else cfg
    plain = {k: v for k, v in plain.items() if k != "hydra"}
    check_finite(plain)  # first: an inf in an integer key is named as such
    schema = PRIMARY_SCHEMAS.get(config_name)
    if schema is not None:
        checked(schema, plain)
        if "policy" in plain:
            check_policy(plain["policy"])


def to_container(cfg: Any, *, throw_on_missing: bool = False) -> Any:
    """Plain python containers (dict/list) from an OmegaConf node (DictConfig or ListConfig;
    interpolations resolved; a ``???`` value raises with ``throw_on_missing``), anything else
    as it is."""
    if isinstance(cfg, Container):
        return OmegaConf.to_container(cfg, resolve=True, throw_on_missing=throw_on_missing)
    return cfg


#: Dotted keys that may hold inf or nan. None: every "no limit" of conf/ is null, never inf
#: (a run with max_hours=inf never stops, a gain of inf diverges). A key added here must say so
#: in its YAML comment.
NON_FINITE_ALLOWED: frozenset[str] = frozenset()


def check_finite(cfg: Any, where: str = "", allowed: Iterable[str] = NON_FINITE_ALLOWED) -> None:
    """Raise ``ValueError`` naming the first inf or nan of a config (nested mappings and lists).

    One rule for every group instead of a finiteness test per key: a non-finite number passes
    ``> 0`` and ``<= high`` tests (nan fails every comparison, so ``nan < 0`` is no error) and
    ends in NaN losses, a run that never stops or diverged physics. ``where``: the dotted path
    of ``cfg`` (``"env"`` for an env config); ``allowed``: dotted keys exempt (list indices
    dropped: ``a.b`` covers ``a.b[0]``). Integers, booleans, strings and null are not checked.
    """
    allowed = frozenset(allowed)

    def walk(node: Any, path: str, key: str) -> None:
        if isinstance(node, Mapping):
            for k, v in node.items():
                walk(v, f"{path}.{k}" if path else str(k), f"{key}.{k}" if key else str(k))
        elif isinstance(node, (list, tuple)):
            for i, v in enumerate(node):
                walk(v, f"{path}[{i}]", key)
        elif (
            isinstance(node, numbers.Real)
            and not isinstance(node, numbers.Integral)
            and not math.isfinite(node)
            and key not in allowed
        ):
            raise ValueError(f"{path}={node!r} must be a finite number (no config key takes inf or nan)")

    walk(cfg, where, where)
