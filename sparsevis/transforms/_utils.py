"""Shared helpers of the ray transforms (private): their arguments declared, and checked by one walker.

A transform declares each constructor argument once, as an :class:`Arg` (its kind, then its rule:
``sparsevis.schema``'s :class:`~sparsevis.schema.rules.Rule` where one fits), and
:func:`check_args` refuses the first value outside its declaration, worded alike for every
transform: ``<who>: <name>=<value> must be <what is allowed>``, a ``TypeError`` for a value of
the wrong kind and a ``ValueError`` for one its rule refuses. What needs the observation (the
number of rays) is refused by :func:`_num_rays` once that is known.
"""

from __future__ import annotations

import math
import numbers
import operator
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import torch
from tensordict.utils import NestedKey
from torchrl.data import TensorSpec

from sparsevis.schema.rules import Relation, Rule

#: The sensor range of the paper (Sec. II-B): 0.1 m to 8 m, as for an Intel RealSense D435.
DEFAULT_LOW = 0.1
DEFAULT_HIGH = 8.0
DEFAULT_RAY_KEY = "rays"


@dataclass(frozen=True)
class Predicate:
    """A rule given as a test and its words, with :class:`Rule`'s ``allows`` and ``describe``."""

    text: str
    allows: Callable[[Any], bool]

    def describe(self) -> str:
        return self.text


def _same(value: Any) -> Any:
    return value


@dataclass(frozen=True)
class Arg:
    """One argument of a transform: a value of ``kind`` (else ``TypeError``), kept as ``keep(value)``,
    which ``rule`` allows (else ``ValueError``); ``None`` is kept as is where ``optional``."""

    kind: Predicate | None = None
    rule: Rule | Predicate | None = None
    keep: Callable[[Any], Any] = _same
    optional: bool = False


def check_args(who: str, declared: Mapping[str, Arg], values: Mapping[str, Any], relations=()) -> dict[str, Any]:
    """``values`` as their ``declared`` arguments keep them, then the ``relations`` between them
    (``Relation``, on the kept values); the first value or relation refused raises."""
    kept = {}
    for name, value in values.items():
        arg = declared[name]
        allowed = " or None" if arg.optional else ""
        if value is None and arg.optional:
            kept[name] = None
            continue
        if arg.kind is not None and not arg.kind.allows(value):
            raise TypeError(f"{who}: {name}={value!r} must be {arg.kind.describe()}{allowed}.")
        kept[name] = arg.keep(value)
        if arg.rule is not None and not arg.rule.allows(kept[name]):
            raise ValueError(f"{who}: {name}={value!r} must be {arg.rule.describe()}{allowed}.")
    for relation in relations:
        if (refusal := relation.refusal(kept, "")) is not None:
            raise ValueError(f"{who}: {refusal}.")
    return kept


def _scalar(value: Any) -> Any:
    """A one-element tensor's number (``fill=torch.tensor(0.1)``); any other value as is."""
    return value.item() if isinstance(value, torch.Tensor) and value.numel() == 1 else value


def _float(value: Any) -> float:
    return float(_scalar(value))


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _is_generators(value: Any) -> bool:
    if isinstance(value, (list, tuple)):
        return bool(value) and all(isinstance(g, torch.Generator) for g in value)
    return isinstance(value, torch.Generator)


REAL = Predicate("a real number", lambda v: _is_real(_scalar(v)))
#: A finite number, kept as a Python float.
FINITE = Arg(REAL, Predicate("finite", math.isfinite), keep=_float)
BOOL = Arg(Predicate("a bool", lambda v: isinstance(v, bool)))
#: A private RNG: one generator, or one per batch row (see :func:`_random`).
GENERATOR = Arg(
    Predicate("a torch.Generator, a non-empty sequence of them (one per batch row)", _is_generators),
    keep=lambda g: list(g) if isinstance(g, (list, tuple)) else g,
    optional=True,
)
OPTIONAL_BOOL = replace(BOOL, optional=True)

#: A sensor range (RayClip's ``low``/``high``, RayNoise's ``clip``): two finite numbers, low < high.
SENSOR_RANGE = {"low": FINITE, "high": FINITE}
LOW_BELOW_HIGH = Relation(("low", "high"), operator.lt, "low must be strictly lower than high, got {low} and {high}")


def _sensor_range(who: str, low: Any, high: Any) -> tuple[float, float]:
    """``(low, high)`` as floats, refused unless finite with ``low < high``."""
    kept = check_args(who, SENSOR_RANGE, {"low": low, "high": high}, (LOW_BELOW_HIGH,))
    return kept["low"], kept["high"]


def _norm_keys(keys: NestedKey | Sequence[NestedKey] | None, default: list) -> list:
    if keys is None:
        return list(default)
    if isinstance(keys, (str, tuple)):
        return [keys]
    return list(keys)


#: Each in_key is written to its out_key.
_KEYS = {"in_keys": Arg(), "out_keys": Arg()}
_KEY_PAIRS = Relation(
    ("in_keys", "out_keys"),
    lambda ins, outs: len(ins) == len(outs),
    "in_keys and out_keys must have the same length, got {in_keys} and {out_keys}",
)


def _in_out_keys(in_keys, out_keys, who: str) -> tuple[list, list]:
    """``in_keys`` default to ``["rays"]``, ``out_keys`` to ``in_keys``; lengths must match."""
    in_keys = _norm_keys(in_keys, [DEFAULT_RAY_KEY])
    keys = {"in_keys": in_keys, "out_keys": _norm_keys(out_keys, in_keys)}
    check_args(who, _KEYS, keys, (_KEY_PAIRS,))
    return keys["in_keys"], keys["out_keys"]


def _num_rays(who: str, shape: Sequence[int], **per_ray: int | None) -> int:
    """The number of rays of a ray observation (or spec) of ``shape``: its last dimension.

    Refuses a shape without one, and each per-ray argument (``name=its length``; ``None``: not
    given per ray) of another length: known only once the transform sees its observation."""
    if len(shape) == 0:
        raise ValueError(f"{who}: the ray observation must have at least one dimension (the rays), got shape ().")
    n = int(shape[-1])
    for name, length in per_ray.items():
        if length not in (None, n):
            raise ValueError(
                f"{who}: {name} has {length} values but the ray observation has {n} rays "
                f"(the last dimension of its shape {tuple(shape)})."
            )
    return n


def _check_float_spec(spec: TensorSpec, who: str) -> None:
    if spec.dtype is None or not spec.dtype.is_floating_point:
        raise TypeError(f"{who} acts on floating-point distances, got a spec of dtype {spec.dtype}.")


def _clip_distances(value: torch.Tensor, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
    """Maps NaN (no hit) to ``high`` and clamps everything into ``[low, high]``.

    ``+inf`` (no hit) is clamped to ``high`` and ``-inf`` to ``low``.
    """
    low = low.to(device=value.device, dtype=value.dtype)
    high = high.to(device=value.device, dtype=value.dtype)
    if value.dtype.is_floating_point:
        value = torch.where(value.isnan(), high, value)
    return value.clamp(low, high)


def _random(fn, shape: torch.Size, generator, device: torch.device, dtype=None) -> torch.Tensor:
    """``fn(shape)`` (``torch.rand`` / ``torch.randn``) on ``device`` from ``generator``.

    With one generator per batch row, row ``i`` (the first dimension) is drawn from the
    ``i``-th alone: what a row receives does not depend on the other rows of the batch."""
    if not isinstance(generator, list):
        gen_device = generator.device if generator is not None else device
        return fn(shape, generator=generator, dtype=dtype, device=gen_device).to(device)
    if len(shape) == 0 or shape[0] != len(generator):
        raise ValueError(
            f"{len(generator)} per-row generators for a batch of shape {tuple(shape)}; "
            "give one generator per row of the first dimension."
        )
    rows = [fn(shape[1:], generator=g, dtype=dtype, device=g.device) for g in generator]
    return torch.stack(rows).to(device)
