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

from typing import Any, Iterable, Mapping

from omegaconf import DictConfig, OmegaConf

from sparsevis.schema import as_plain, check_finite, register_configs  # noqa: F401 - check_finite re-exported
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
    as it is (``sparsevis.schema.as_plain``)."""
    return as_plain(cfg, throw_on_missing=throw_on_missing)


def plain_config(cfg: Any) -> dict:
    """A composed primary config as plain containers, without Hydra's own node."""
    return {k: v for k, v in to_container(cfg).items() if k != "hydra"}


def typed_config(config_name: str, cfg: Any) -> Any:
    """A composed primary config as its schema's dataclasses (``sparsevis.schema.typed``), held
    to the same rules as :func:`check_config_schema`: what an entry point hands its components.
    ``policy``, which the primary schemas leave untyped (its options differ), is typed by its
    option's schema (``policy_schema``: a network's, a checkpoint's, the scripted policy's)."""
    from sparsevis.schema import PRIMARY_SCHEMAS, policy_schema, typed

    plain = plain_config(cfg)
    settings = typed(PRIMARY_SCHEMAS[config_name], plain)
    policy = plain.get("policy")
    if isinstance(policy, Mapping):
        settings.policy = typed(policy_schema(policy), policy, "policy")
    return settings


def load_yaml(path: str) -> Any:
    """A YAML file of ``conf/`` as plain containers (interpolations resolved)."""
    return to_container(OmegaConf.load(path))


def compose_plain(config_name: str, overrides: Iterable[str] = ()) -> dict:
    """:func:`compose` as plain containers (what the bench entry points read)."""
    return plain_config(compose(config_name, overrides))


def _override_keys(overrides: Iterable[str], prefix: str) -> list[str]:
    """Dotted keys below ``prefix.`` that the command-line ``overrides`` set."""
    keys = []
    for o in overrides:
        key = o.split("=", 1)[0].lstrip("+~")
        if key.startswith(prefix + "."):
            keys.append(key[len(prefix) + 1 :])
    return keys


def command_line_values(cfg: Any, overrides: Iterable[str], prefix: str) -> dict:
    """The values (as composed in ``cfg``) of the ``prefix.*`` keys the overrides set, nested."""
    root = OmegaConf.create(to_container(cfg))
    out = OmegaConf.create({})
    for key in _override_keys(overrides, prefix):
        value = OmegaConf.select(root, f"{prefix}.{key}", throw_on_missing=False)
        OmegaConf.update(out, key, value, force_add=True)
    return to_container(out)


def command_line_sets(overrides: Iterable[str], prefix: str, key: str) -> bool:
    """Whether the command-line ``overrides`` set ``prefix.key`` or a key below it."""
    return any(k.split(".")[0] == key for k in _override_keys(overrides, prefix))


def merge_values(base: Any, update: Any) -> dict:
    """``update`` merged over ``base`` (OmegaConf's merge), as plain containers."""
    merged = OmegaConf.merge(OmegaConf.create(to_container(base)), OmegaConf.create(update))
    return OmegaConf.to_container(merged, resolve=True)
