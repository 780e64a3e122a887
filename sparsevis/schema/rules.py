"""The range or the choices a schema field allows, written beside the field, checked by one walker.

``kp: float = ruled(gt=0)`` declares that ``kp`` must be > 0; :func:`check_rules` walks a
config along its schema (nested dataclasses and ``Dict[str, <dataclass>]`` included) and
refuses the first value outside its field's rule, naming the key, the value and what is
allowed. ``checked`` (``sparsevis.schema``) runs it on every config it merges, so one
declaration serves the command line, saved configs and ``make_env`` dicts alike. What a
field's rule cannot say (relations between fields: a control step that is a multiple of the
physics step, ``min_height < max_height``, names of the robot's bodies) stays in the
validator of the module that owns the relation.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import typing
from dataclasses import dataclass, field
from typing import Any, Mapping

from omegaconf import MISSING

__all__ = ["Rule", "ruled", "check_rules"]


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _num(x: float) -> str:
    if x == math.pi:
        return "pi"
    return str(int(x)) if float(x).is_integer() else f"{x:g}"


@dataclass(frozen=True)
class Rule:
    """Bounds (``gt``, ``ge``, ``lt``, ``le``), ``choices``, a list ``length`` (or at least
    ``min_length`` elements); ``each``: the bounds hold for every element of a list; ``span``:
    one number or a ``[low, high]`` pair with ``low <= high``, the bounds holding for both ends;
    ``integer``: an integer (not a bool). ``unit`` only words the message."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple | None = None
    length: int | None = None
    min_length: int | None = None
    each: bool = False
    span: bool = False
    integer: bool = False
    unit: str = ""

    def _bounds_text(self) -> str:
        low = f"({_num(self.gt)}" if self.gt is not None else f"[{_num(self.ge)}" if self.ge is not None else ""
        high = f"{_num(self.lt)})" if self.lt is not None else f"{_num(self.le)}]" if self.le is not None else ""
        if low and high:
            text = f"in {low}, {high}"
        elif low:
            text = f"{'>' if self.gt is not None else '>='} {low[1:]}"
        elif high:
            text = f"{'<' if self.lt is not None else '<='} {high[:-1]}"
        else:
            return ""
        return f"{text} {self.unit}".rstrip()

    def describe(self) -> str:
        """What the rule allows, as the end of "must be ...": ``> 0``, ``an integer >= 1``, ..."""
        if self.choices is not None:
            return f"one of {list(self.choices)}"
        bounds = self._bounds_text()
        if self.span:
            return f"a number or a [low, high] pair with low <= high{', each ' + bounds if bounds else ''}"
        if self.length is not None:
            return f"a list of {self.length} numbers" + (f", each {bounds}" if self.each and bounds else "")
        at_least = f" (at least {self.min_length})" if self.min_length else ""
        if self.each:
            return f"a list of numbers{at_least}, each {bounds}"
        if self.min_length:
            return f"a list{at_least}"
        return f"an integer {bounds}" if self.integer else bounds

    def _in_bounds(self, x: Any) -> bool:
        if not _is_number(x) or (self.integer and not isinstance(x, numbers.Integral)):
            return False
        return (
            (self.gt is None or x > self.gt)
            and (self.ge is None or x >= self.ge)
            and (self.lt is None or x < self.lt)
            and (self.le is None or x <= self.le)
        )

    def allows(self, value: Any) -> bool:
        if self.choices is not None:
            return value in self.choices
        if self.span:
            pair = [value, value] if _is_number(value) else value
            return (
                isinstance(pair, (list, tuple))
                and len(pair) == 2
                and all(map(self._in_bounds, pair))
                and pair[0] <= pair[1]
            )
        if self.length is not None or self.min_length is not None or self.each:
            if not isinstance(value, (list, tuple)) or len(value) < (self.min_length or 0):
                return False
            if self.length is not None and len(value) != self.length:
                return False
            return all(map(self._in_bounds, value)) if self.each else True
        return self._in_bounds(value)


def ruled(default: Any = MISSING, *, default_factory: Any = None, **rule: Any) -> Any:
    """A dataclass field holding ``Rule(**rule)`` in its metadata (``default`` as ``field``'s)."""
    meta = {"rule": Rule(**rule)}
    if default_factory is not None:
        return field(default_factory=default_factory, metadata=meta)
    return field(default=default, metadata=meta)


def _optional(hint: Any) -> bool:
    """``Optional[...]``: ``None`` is a value of the field, not one its rule must allow."""
    return typing.get_origin(hint) is typing.Union and type(None) in typing.get_args(hint)


def _dataclass_of(hint: Any) -> tuple[type | None, bool]:
    """(dataclass, is a ``Dict[str, dataclass]``) behind a type hint (``Optional`` unwrapped)."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    if typing.get_origin(hint) is typing.Union and len(args) == 1:
        hint, args = args[0], list(typing.get_args(args[0]))
    if dataclasses.is_dataclass(hint):
        return hint, False
    if typing.get_origin(hint) in (dict, typing.Dict) and len(args) == 2 and dataclasses.is_dataclass(args[1]):
        return args[1], True
    return None, False


@functools.lru_cache(maxsize=None)
def _fields(schema: type) -> tuple[tuple[str, Rule | None, bool, type | None, bool], ...]:
    """(name, rule, is ``Optional``, inner dataclass, is a ``Dict`` of it) of each field of
    ``schema``, worked out once per schema (a terrain config is checked every episode)."""
    hints = typing.get_type_hints(schema)
    return tuple(
        (f.name, f.metadata.get("rule"), _optional(hints[f.name]), *_dataclass_of(hints[f.name]))
        for f in dataclasses.fields(schema)
    )


def check_rules(schema: type, cfg: Any, where: str = "") -> None:
    """``ValueError`` for the first value of ``cfg`` (a plain mapping, merged over ``schema``)
    that its field's rule refuses: ``<where>.<key>=<value> must be <what the rule allows>``."""
    from sparsevis.schema import ConfigError

    if not isinstance(cfg, Mapping):
        return
    for name, rule, optional, inner, is_dict in _fields(schema):
        if name not in cfg:
            continue
        value, path = cfg[name], f"{where}.{name}" if where else name
        if rule is not None and not (value is None and optional) and not rule.allows(value):
            raise ConfigError(f"{path}={value!r} must be {rule.describe()}")
        if inner is None or not isinstance(value, Mapping):
            continue
        for key, item in value.items() if is_dict else [(None, value)]:
            check_rules(inner, item, path if key is None else f"{path}.{key}")
