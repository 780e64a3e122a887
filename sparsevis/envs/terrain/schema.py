"""The parameter schema of ``env.terrain``: defaults and one rule per key.

Every rule takes ``(value, path)`` and returns the parsed value, or raises ``ValueError``
naming the key (``path``), the value and what is allowed. ``_resolve_params`` checks a
kind's block over the defaults; :func:`~.generators.validate_terrain_config` checks a
whole config (including its worst case against the pool and the ground plane).
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .spec import MAX_HEIGHT, TERRAIN_KINDS

# Fallback values, documented equal to conf/terrain/paper.yaml (a test pins this).
DEFAULT_CONFIG: dict[str, Any] = {
    "max_boxes": 32,
    "half_width": 2.0,
    "friction": 1.0,
    "ground_size": [50.0, 50.0],
    "start_x": [1.0, 2.0],
    "goal_margin": 0.5,
    "flat": {},
    "step": {"height": [0.10, 0.20], "platform_length": 2.0},
    "ramp": {"slope_deg": [5.7, 11.3], "ramp_length": 1.5, "plateau_length": 1.0},
    "stairs": {"riser": [0.10, 0.20], "tread": 0.30, "n_steps": 4, "landing_length": 1.0},
    "barriers": {"sizes": [0.10, 0.15, 0.20], "spacing": 1.5, "shuffle": False},
    "ditches": {
        "height": 0.15,
        "gaps": [0.05, 0.10, 0.15, 0.20, 0.30, 0.40],
        "platform_length": 0.8,
        "shuffle": False,
    },
    "alternating_stairs": {
        "riser": [0.10, 0.20],
        "tread": [0.20, 0.55],
        "n_steps": 4,
        "landing_length": 1.0,
        "block_gap": 1.0,
    },
}
_SETTINGS = ("max_boxes", "half_width", "friction", "ground_size", "start_x", "goal_margin")


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _is_sequence(v) -> bool:
    return isinstance(v, Sequence) and not isinstance(v, (str, bytes))


def _number(v, path, *, low=None, high=None, low_open=False, what="") -> float:
    if not _is_number(v):
        raise ValueError(f"{path}: expected a number{what}, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"{path}: expected a finite number{what}, got {v!r}")
    if low is not None and (v < low or (low_open and v == low)):
        raise ValueError(f"{path}: {v!r} is out of range; allowed{what}")
    if high is not None and v > high:
        raise ValueError(f"{path}: {v!r} is out of range; allowed{what}")
    return v


def _length(v, path) -> float:
    return _number(v, path, low=0.0, low_open=True, what=" length > 0 m")


def _nonneg_length(v, path) -> float:
    return _number(v, path, low=0.0, what=" length >= 0 m")


def _height(v, path) -> float:
    return _number(v, path, low=0.0, low_open=True, high=MAX_HEIGHT, what=f" height in (0, {MAX_HEIGHT}] m")


def _range_of(check, what):
    """A [low, high] pair (or one number meaning [v, v]) whose ends pass ``check``."""

    def parse(v, path):
        pair = [v, v] if _is_number(v) else v
        if not _is_sequence(pair) or len(pair) != 2:
            raise ValueError(f"{path}: expected [low, high] ({what}) or one number, got {v!r}")
        low, high = (check(e, path) for e in pair)
        if low > high:
            raise ValueError(f"{path}: low {low!r} > high {high!r} in {list(pair)!r}; need low <= high")
        return (low, high)

    return parse


def _list_of(check, what):
    def parse(v, path):
        if not _is_sequence(v) or len(v) == 0:
            raise ValueError(f"{path}: expected a non-empty list of {what}, got {v!r}")
        return tuple(check(e, f"{path}[{i}]") for i, e in enumerate(v))

    return parse


def _count(v, path) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 1:
        raise ValueError(f"{path}: expected an integer >= 1, got {v!r}")
    return int(v)


def _flag(v, path) -> bool:
    if not isinstance(v, (bool, np.bool_)):
        raise ValueError(f"{path}: expected true or false, got {v!r}")
    return bool(v)


def _slope(v, path) -> float:
    return _number(v, path, low=0.0, low_open=True, high=45.0, what=" slope in (0, 45] deg")


_PARAM_RULES: dict[str, dict[str, Callable]] = {
    "flat": {},
    "step": {"height": _range_of(_height, "m"), "platform_length": _length},
    "ramp": {
        "slope_deg": _range_of(_slope, "deg"),
        "ramp_length": _length,
        "plateau_length": _nonneg_length,
    },
    "stairs": {
        "riser": _range_of(_height, "m"),
        "tread": _length,
        "n_steps": _count,
        "landing_length": _length,
    },
    "barriers": {
        "sizes": _list_of(_height, "square-section sizes in m"),
        "spacing": _nonneg_length,
        "shuffle": _flag,
    },
    "ditches": {
        "height": _height,
        "gaps": _list_of(_length, "gap widths in m"),
        "platform_length": _length,
        "shuffle": _flag,
    },
    "alternating_stairs": {
        "riser": _range_of(_height, "m"),
        "tread": _range_of(_length, "m"),
        "n_steps": _count,
        "landing_length": _length,
        "block_gap": _nonneg_length,
    },
}

_SETTING_RULES: dict[str, Callable] = {
    "max_boxes": _count,
    "half_width": _length,
    "friction": lambda v, path: _number(v, path, low=0.0, low_open=True, what=" friction > 0"),
    "ground_size": lambda v, path: tuple(
        _length(e, f"{path}[{i}]") for i, e in enumerate(_pair(v, path, "[x half-size, y half-size] in m"))
    ),
    "start_x": _range_of(_nonneg_length, "m"),
    "goal_margin": _nonneg_length,
}


def _pair(v, path, what):
    if not _is_sequence(v) or len(v) != 2:
        raise ValueError(f"{path}: expected {what}, got {v!r}")
    return v


def _unknown_key(path: str, key, allowed) -> ValueError:
    allowed = sorted(allowed)
    close = difflib.get_close_matches(str(key), allowed, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return ValueError(f"{path}: unknown key {key!r}{hint}; allowed: {', '.join(allowed) or 'none'}")


def _check_kind(kind: str) -> None:
    if kind not in TERRAIN_KINDS:
        raise ValueError(f"unknown terrain kind {kind!r}; allowed kinds: {', '.join(TERRAIN_KINDS)}")


def _resolve_params(kind: str, params: Mapping | None, path: str | None = None) -> dict[str, Any]:
    """The kind's parameters: config values checked and parsed over the defaults."""
    _check_kind(kind)
    path = path or f"terrain.{kind}"
    params = {} if params is None else params
    if not isinstance(params, Mapping):
        raise ValueError(f"{path}: expected a mapping of parameters, got {params!r}")
    rules = _PARAM_RULES[kind]
    for key in params:
        if key not in rules:
            raise _unknown_key(path, key, rules)
    merged = {**DEFAULT_CONFIG[kind], **params}
    return {key: rule(merged[key], f"{path}.{key}") for key, rule in rules.items()}


def _resolve_settings(cfg: Mapping) -> dict[str, Any]:
    merged = {key: cfg.get(key, DEFAULT_CONFIG[key]) for key in _SETTINGS}
    return {key: _SETTING_RULES[key](merged[key], f"terrain.{key}") for key in _SETTINGS}
