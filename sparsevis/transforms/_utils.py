"""Shared helpers of the ray transforms (private): their arguments declared as schemas, checked by one walker.

A transform declares its constructor arguments once, as the fields of a small dataclass whose
metadata holds each one's rule (``sparsevis.schema``'s :class:`~sparsevis.schema.rules.Rule`, or
a :class:`Predicate` where no bound or choice fits) and whose ``RELATIONS`` are the rules between
them: ``sparsevis.schema.rules.check_rules`` refuses the first value outside its declaration, as
for a config, worded alike for every transform: ``<who>.<name>=<value> must be <what is allowed>``
(a ``ConfigError``, a ``ValueError``). What needs the observation (its dtype, its number of rays)
is declared the same way, in :class:`RayObservation`, and checked once the transform sees it.
"""

from __future__ import annotations

import math
import numbers
import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import torch
from tensordict.utils import NestedKey

from sparsevis.schema.rules import Relation, check_rules

#: The sensor range of the paper (Sec. II-B): 0.1 m to 8 m, as for an Intel RealSense D435.
DEFAULT_LOW = 0.1
DEFAULT_HIGH = 8.0
DEFAULT_RAY_KEY = "rays"


@dataclass(frozen=True)
class Predicate:
    """A rule given as a test and its words, with :class:`Rule`'s ``allows`` and ``describe``
    (what the walker reads of a field's rule)."""

    text: str
    allows: Callable[[Any], bool]

    def describe(self) -> str:
        return self.text


def arg(rule: Any = None) -> Any:
    """A field of an argument schema whose ``rule`` (a ``Rule`` or a :class:`Predicate`) the walker checks;
    an ``Optional`` field also takes ``None``. The schemas are never built: no default is needed."""
    return field(metadata={"rule": rule} if rule is not None else {})


def _scalar(value: Any) -> Any:
    """A one-element tensor's number (``fill=torch.tensor(0.1)``); any other value as is."""
    return value.item() if isinstance(value, torch.Tensor) and value.numel() == 1 else value


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _is_generators(value: Any) -> bool:
    if isinstance(value, (list, tuple)):
        return bool(value) and all(isinstance(g, torch.Generator) for g in value)
    return isinstance(value, torch.Generator)


def _generators(value: Any) -> Any:
    """A private RNG as the transforms keep it: one generator, a list of them (one per batch row), or None."""
    return list(value) if isinstance(value, (list, tuple)) else value


#: A finite number (a one-element tensor is given as its number, see :func:`_scalar`).
FINITE = Predicate("a finite number", lambda v: _is_real(v) and math.isfinite(v))
BOOL = Predicate("a bool", lambda v: isinstance(v, bool))
#: A private RNG: one generator, or one per batch row (see :func:`_random`).
GENERATORS = Predicate("a torch.Generator or a non-empty sequence of them (one per batch row)", _is_generators)


@dataclass(frozen=True)
class KeyArgs:
    """The keys every transform takes: each in_key is written to its out_key."""

    in_keys: Any = arg()
    out_keys: Any = arg()

    RELATIONS = (
        Relation(
            ("in_keys", "out_keys"),
            lambda ins, outs: len(ins) == len(outs),
            "in_keys and out_keys must have the same length, got {in_keys} and {out_keys}",
        ),
    )


#: A sensor range (RayClip's ``low``/``high``, RayNoise's ``clip``): low < high.
LOW_BELOW_HIGH = Relation(("low", "high"), operator.lt, "low must be strictly lower than high, got {low} and {high}")


@dataclass(frozen=True)
class ClipArgs(KeyArgs):
    """RayClip's arguments; ``low`` and ``high`` alone: RayNoise's ``clip`` range."""

    low: float = arg(FINITE)
    high: float = arg(FINITE)

    RELATIONS = (*KeyArgs.RELATIONS, LOW_BELOW_HIGH)


def _sensor_range(who: str, low: Any, high: Any) -> tuple[float, float]:
    """``(low, high)`` as floats, refused unless finite with ``low < high``."""
    low, high = _scalar(low), _scalar(high)
    check_rules(ClipArgs, {"low": low, "high": high}, who)
    return float(low), float(high)


def _norm_keys(keys: NestedKey | Sequence[NestedKey] | None, default: list) -> list:
    if keys is None:
        return list(default)
    if isinstance(keys, (str, tuple)):
        return [keys]
    return list(keys)


def _in_out_keys(in_keys, out_keys) -> dict[str, list]:
    """``in_keys`` default to ``["rays"]``, ``out_keys`` to ``in_keys`` (their lengths: ``KeyArgs``)."""
    in_keys = _norm_keys(in_keys, [DEFAULT_RAY_KEY])
    return {"in_keys": in_keys, "out_keys": _norm_keys(out_keys, in_keys)}


def _agrees(name: str) -> Relation:
    """A per-ray argument of ``name``'s length agrees with the observation's number of rays."""
    return Relation(
        ("shape", name),
        lambda shape, length: length == shape[-1],
        f"{name} has {{{name}.value}} values but the ray observation has {{rays}} rays "
        "(the last dimension of {shape})",
        facts=lambda shape, length: {"rays": shape[-1]},
    )


@dataclass(frozen=True)
class RayObservation:
    """A ray observation (or its spec) as a transform meets it, and what must agree with its number
    of rays (its last dimension): the lengths of the per-ray arguments and the highest ray number,
    each given only where the transform has one (an absent key is not held to its relation)."""

    dtype: Any = arg(Predicate("a floating-point dtype (distances)", lambda d: d is not None and d.is_floating_point))
    shape: Any = arg(Predicate("a shape with at least one dimension (the rays)", lambda shape: len(shape) > 0))
    mask: int = arg()
    std: int = arg()
    ray: int = arg()

    RELATIONS = (
        _agrees("mask"),
        _agrees("std"),
        Relation(
            ("shape", "ray"),
            lambda shape, ray: ray <= shape[-1],
            "ray number {ray.value} is outside 1..{rays} (the ray observation has {rays} rays: "
            "the last dimension of {shape})",
            facts=lambda shape, ray: {"rays": shape[-1]},
        ),
    )


def _num_rays(who: str, shape: Sequence[int], **observed: Any) -> int:
    """The number of rays of a ray observation (or spec) of ``shape``: its last dimension, once
    :class:`RayObservation` holds of it and of what else is ``observed`` (``dtype=``, a per-ray
    argument's length ``mask=``/``std=``, ``ray=`` the highest ray number; ``None``: not given)."""
    given = {name: value for name, value in observed.items() if value is not None}
    check_rules(RayObservation, {"shape": tuple(shape), **given}, f"{who} observation")
    return int(shape[-1])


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
