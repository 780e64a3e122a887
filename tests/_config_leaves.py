"""Every number of a config, for the tests that set each one to inf or nan in turn."""

from __future__ import annotations

import copy

#: What sparsevis.config.check_finite says of a refused value.
FINITE = "must be a finite number (no config key takes inf or nan)"


def number_leaves(node, path: str = ""):
    """Dotted paths (list elements as ``key[i]``) of every int or float of a config."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from number_leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from number_leaves(v, f"{path}[{i}]")
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield path


def with_leaf(cfg, path: str, value):
    """A deep copy of ``cfg`` with the leaf at ``path`` (as ``number_leaves`` names it) set."""
    cfg = copy.deepcopy(cfg)
    *parents, leaf = path.replace("[", ".[").split(".")
    key = lambda p: int(p[1:-1]) if p.startswith("[") else p  # noqa: E731
    node = cfg
    for p in parents:
        node = node[key(p)]
    node[key(leaf)] = value
    return cfg
