"""The installed config folder (``conf/``, the package ``sparsevis.conf``) and the options of
each of its groups: what a key naming a group's file (``scenario=``, ``study=``) may name.
Read from the files, so that a new YAML is an option at once; below every other module."""

from __future__ import annotations

import os
import textwrap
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


def group_listing() -> str:
    """One line per group of ``conf/`` (nested ones as ``curriculum/stage``): its options."""
    root = config_dir()
    lines = []
    for folder, subdirs, _ in sorted(os.walk(root)):
        subdirs[:] = sorted(d for d in subdirs if not d.startswith(("_", ".")))
        group = os.path.relpath(folder, root)
        options = group_options(group) if group != "." else []
        if options:
            lines.append(
                textwrap.fill(f"{group}: {', '.join(options)}", 100, initial_indent="  ", subsequent_indent="    ")
            )
    return "\n".join(lines)
