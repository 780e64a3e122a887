"""The range or the choices a schema field allows, written beside the field, checked by one walker.

``kp: float = ruled(gt=0)`` declares that ``kp`` must be > 0; :func:`check_rules` walks a
config along its schema (nested dataclasses and ``Dict[str, <dataclass>]`` included) and
refuses the first value outside its field's rule, naming the key, the value and what is
allowed. ``checked`` (``sparsevis.schema``) runs it on every config it merges, so one
declaration serves the command line, saved configs and ``make_env`` dicts alike.

Rules between fields are declared the same way, beside the schema they constrain: a class
attribute ``RELATIONS = (Relation(("control_dt", "physics_dt"), is_multiple, "{control_dt}
must be a multiple of {physics_dt}"), ...)``. The walker runs them after every field's rule
of the whole config (so a relation reads values already in their ranges), and the message
names each key by its dotted path with its value. A field whose schema depends on one of its
keys (``env.terrain_levels``' ``rule``) is declared with ``tagged(...)``. No key takes an inf
or nan: :func:`check_finite` refuses one anywhere in a config the walker is given. What needs more
than the config's values (files on disk, the machine's devices, installed packages) stays in
the validator of the module that owns it.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import numbers
import typing
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from omegaconf import MISSING, Container, OmegaConf
from omegaconf.errors import ConfigKeyError, OmegaConfBaseException

__all__ = ["Rule", "Relation", "Tagged", "ruled", "tagged", "check_rules", "check_finite", "is_multiple"]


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
    ``integer``: an integer (not a bool); ``integral``: an integer or a float of integral value
    (a count written ``1e9``; not a bool, nor inf). ``unit`` only words the message."""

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
    integral: bool = False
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
        return f"an integer {bounds}" if self.integer or self.integral else bounds

    def _in_bounds(self, x: Any) -> bool:
        if not _is_number(x) or (self.integer and not isinstance(x, numbers.Integral)):
            return False
        if self.integral and not isinstance(x, numbers.Integral) and not float(x).is_integer():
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


def is_multiple(x: float, step: float, tol: float = 1e-6) -> bool:
    """``x`` is a whole number of ``step`` (within ``tol`` of one, for float round-off)."""
    ratio = x / step
    return abs(ratio - round(ratio)) <= tol


@dataclass(frozen=True)
class Shown:
    """A value a relation read, as its message shows it: ``{name}`` is ``path=value``,
    ``{name.key}`` the dotted path alone, ``{name.value}`` the value alone."""

    key: str
    value: Any

    def __str__(self) -> str:
        return f"{self.key}={self.value!r}"


@dataclass(frozen=True)
class Relation:
    """A rule between fields of one schema, declared in its ``RELATIONS``.

    ``holds(*values)`` must be true of the values at ``keys`` (dotted paths relative to the
    schema: ``"control_dt"``, ``"env.num_envs"``). Otherwise ``message`` is raised, formatted
    with each key's last part as a :class:`Shown` (``{physics_dt}`` -> ``env.physics_dt=0.0025``),
    or with ``names`` where two keys end alike (``env.backend``, ``collector.backend``), and
    with the entries of ``facts(*values)`` (what the message reports beyond the values it read,
    e.g. a product). A config lacking one of the keys is not held to the relation: the
    partial checks of some fields (``CommandRange``, a terrain kind's block) skip it.
    """

    keys: tuple[str, ...]
    holds: Callable[..., bool]
    message: str
    facts: Callable[..., Mapping] | None = None
    names: tuple[str, ...] | None = None

    def __post_init__(self):
        names = self.shown_names
        assert len(names) == len(self.keys), f"a relation names each of its keys once: {self.keys}, {names}"
        assert len(set(names)) == len(names), f"a relation's keys need distinct names: {self.keys}, {names}"

    @property
    def shown_names(self) -> tuple[str, ...]:
        """The names its message formats each key's value under."""
        return self.names or tuple(k.rsplit(".", 1)[-1] for k in self.keys)

    def refusal(self, cfg: Mapping, where: str) -> str | None:
        """The message for ``cfg`` (the schema's mapping at dotted path ``where``), or ``None``
        where the relation holds or a key is absent."""
        values = [_at(cfg, key) for key in self.keys]
        if any(v is _ABSENT for v in values) or self.holds(*values):
            return None
        shown = {
            name: Shown(f"{where}.{k}" if where else k, v) for name, k, v in zip(self.shown_names, self.keys, values)
        }
        return self.message.format(**shown, **(self.facts(*values) if self.facts else {}))


_ABSENT = object()


def _at(cfg: Mapping, dotted: str) -> Any:
    node = cfg
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return _ABSENT
        node = node[part]
    return node


@dataclass(frozen=True)
class Tagged:
    """A field holding null or a mapping whose schema its ``tag`` key names (``rule: progress``
    picks ``ProgressLevelsConfig``; ``default`` where the key is left out). OmegaConf 2.3 has
    no tagged unions, so the field is ``Any`` and the walker merges the value over the schema
    its tag picks (``sparsevis.schema.checked``: unknown keys, types, rules, relations)."""

    tag: str
    schemas: Mapping[str, type]
    default: str

    def check(self, value: Any, path: str) -> None:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{path}={value!r} must be null or a mapping (its keys: those of its {self.tag})")
        kind = value.get(self.tag, self.default)
        if kind not in self.schemas:
            raise ConfigError(f"{path}.{self.tag}={kind!r} must be {Rule(choices=tuple(self.schemas)).describe()}")
        checked(self.schemas[kind], value, path)


def tagged(tag: str, schemas: Mapping[str, type], default: str) -> Any:
    """A dataclass field, null by default, holding :class:`Tagged` in its metadata."""
    return field(default=None, metadata={"tagged": Tagged(tag, schemas, default)})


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
def _fields(schema: type) -> tuple[tuple[str, Rule | Tagged | None, bool, type | None, bool, bool], ...]:
    """(name, rule or :class:`Tagged`, is ``Optional``, inner dataclass, is a ``Dict`` of it, its
    relations are checked) of each field of ``schema``, worked out once per schema (a terrain config is
    checked every episode). ``metadata={"relations": False}``: a nested config that is only a
    base merged into others (evaluation's ``env``), whose relations hold of those."""
    hints = typing.get_type_hints(schema)
    return tuple(
        (
            f.name,
            f.metadata.get("rule") or f.metadata.get("tagged"),
            _optional(hints[f.name]),
            *_dataclass_of(hints[f.name]),
            f.metadata.get("relations", True),
        )
        for f in dataclasses.fields(schema)
    )


def _items(inner: type | None, is_dict: bool, value: Any, path: str) -> list[tuple[Mapping, str]]:
    """(mapping, dotted path) of a nested schema's value: itself, or each entry of a ``Dict`` of it."""
    if inner is None or not isinstance(value, Mapping):
        return []
    pairs = value.items() if is_dict else [(None, value)]
    return [(item, path if key is None else f"{path}.{key}") for key, item in pairs if isinstance(item, Mapping)]


#: What :func:`check_finite` says of an inf or nan.
NOT_FINITE = "must be a finite number (no config key takes inf or nan)"


def check_finite(cfg: Any, where: str = "") -> None:
    """``ConfigError`` naming the first inf or nan of ``cfg`` (nested mappings and lists, list
    elements as ``key[i]``), whatever its field's type or rule: a nan passes every bound (``nan
    < 0`` is false) and an inf every lower one; either ends in NaN losses, a run that never
    stops or diverged physics. Every "no limit" of ``conf/`` is null."""
    if isinstance(cfg, Mapping):
        for key, value in cfg.items():
            check_finite(value, f"{where}.{key}" if where else str(key))
    elif isinstance(cfg, (list, tuple)):
        for i, value in enumerate(cfg):
            check_finite(value, f"{where}[{i}]")
    elif _is_number(cfg) and not math.isfinite(cfg):
        raise ConfigError(f"{where}={cfg!r} {NOT_FINITE}")


def check_rules(schema: type, cfg: Any, where: str = "") -> None:
    """``ValueError`` for the first inf or nan of ``cfg`` (a plain mapping, merged over
    ``schema``; :func:`check_finite`), then for the first value that its field's rule refuses:
    ``<where>.<key>=<value> must be <what the rule allows>``; then for the first relation
    (``RELATIONS``) of any schema in it that does not hold."""
    if isinstance(cfg, Mapping):
        check_finite(cfg, where)
        _check_fields(schema, cfg, where)
        _check_relations(schema, cfg, where)


def _check_fields(schema: type, cfg: Mapping, where: str) -> None:
    for name, rule, optional, inner, is_dict, _ in _fields(schema):
        if name not in cfg:
            continue
        value, path = cfg[name], f"{where}.{name}" if where else name
        if isinstance(rule, Tagged):
            if value is not None:
                rule.check(value, path)
        elif rule is not None and not (value is None and optional) and not rule.allows(value):
            raise ConfigError(f"{path}={value!r} must be {rule.describe()}")
        for item, item_path in _items(inner, is_dict, value, path):
            _check_fields(inner, item, item_path)


def _check_relations(schema: type, cfg: Mapping, where: str) -> None:
    """The nested schemas' relations first (the local rules), then ``schema``'s own."""
    for name, _, _, inner, is_dict, with_relations in _fields(schema):
        if with_relations and name in cfg:
            for item, path in _items(inner, is_dict, cfg[name], f"{where}.{name}" if where else name):
                _check_relations(inner, item, path)
    for relation in getattr(schema, "RELATIONS", ()):
        refusal = relation.refusal(cfg, where)
        if refusal is not None:
            raise ConfigError(refusal)


# ---------------------------------------------------------------- a config merged over its schema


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


def as_plain(cfg: Any, *, throw_on_missing: bool = False) -> Any:
    """Plain python containers (dict/list) from an OmegaConf node (DictConfig or ListConfig;
    interpolations resolved; a ``???`` value raises with ``throw_on_missing``), anything else
    as it is: how a builder that takes a mapping (``terrain_config``, ``curriculum_from_config``)
    accepts a composed node at its boundary."""
    if isinstance(cfg, Container):
        return OmegaConf.to_container(cfg, resolve=True, throw_on_missing=throw_on_missing)
    return cfg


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


def retyped(schema: type, cfg: Any, where: str = "", *more: Mapping) -> Any:
    """:func:`typed` that also takes an instance of ``schema``: one with nothing merged over it
    is returned as it is (checked where it was made, e.g. a run's ``TrainConfig`` section);
    one with ``more`` over it is merged as its plain form and checked again."""
    if isinstance(cfg, schema):
        if not any(more):
            return cfg
        cfg = dataclasses.asdict(cfg)
    return typed(schema, cfg, where, *more)
