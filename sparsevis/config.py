"""Where the Hydra configs live and how code composes them.

The configs are the top-level ``conf/`` folder of the repository, installed as the package
``sparsevis.conf`` (see pyproject.toml), so ``pkg://sparsevis.conf`` and ``config_dir()``
resolve from editable and regular installs alike. The YAML files are the single source of
truth for every default; each names its typed schema (``sparsevis/schema/``) in its defaults
list, so unknown keys, missing values and wrong types fail at composition, and the schema's
walker refuses an inf or nan anywhere in a config (``check_finite``). Importing this module registers
the schemas with Hydra's ConfigStore (every composition, ``@hydra.main`` included, comes after).
"""

from __future__ import annotations

from typing import Any, Iterable

from omegaconf import Container, DictConfig, OmegaConf

from sparsevis.schema import check_finite, register_configs  # noqa: F401 - check_finite re-exported
from sparsevis.schema.options import CONFIG_PACKAGE, config_dir  # noqa: F401 - re-exported

register_configs()  # before any composition: train, evaluate and demo import this module first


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
    """``ConfigError`` (a ``ValueError``) naming the first key of a composed primary config that
    its schema refuses: what composition lets through (a ``+key=value`` the schema does not have,
    a ``???`` left missing, an inf or nan, a value outside its rule) and its policy option's keys."""
    from sparsevis.schema import PRIMARY_SCHEMAS, check_policy, checked

    plain = {k: v for k, v in to_container(cfg).items() if k != "hydra"}
    checked(PRIMARY_SCHEMAS[config_name], plain)  # every primary config of conf/ has its schema
    check_policy(plain.get("policy"))


def to_container(cfg: Any, *, throw_on_missing: bool = False) -> Any:
    """Plain python containers (dict/list) from an OmegaConf node (DictConfig or ListConfig;
    interpolations resolved; a ``???`` value raises with ``throw_on_missing``), anything else
    as it is."""
    if isinstance(cfg, Container):
        return OmegaConf.to_container(cfg, resolve=True, throw_on_missing=throw_on_missing)
    return cfg
