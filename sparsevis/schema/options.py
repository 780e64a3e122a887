"""The installed config folder (``conf/``, the package ``sparsevis.conf``) and the options of
each of its groups: what a key naming a group's file (``scenario=``, ``study=``) may name.
Read from the files, so that a new YAML is an option at once; below every other module."""

from __future__ import annotations

import os
from importlib import resources

CONFIG_PACKAGE = "sparsevis.conf"


def config_dir() -> str:
    """Absolute path of the installed config folder."""
    return str(resources.files(CONFIG_PACKAGE))


def group_dir(group: str) -> str:
    return os.path.join(config_dir(), group)


def group_options(group: str) -> list[str]:
    """Names of ``conf/<group>/*.yaml`` (files starting with ``_`` excluded), sorted."""
    d = group_dir(group)
    if not os.path.isdir(d):
        return []
    return sorted(f[:-5] for f in os.listdir(d) if f.endswith(".yaml") and not f.startswith("_"))
