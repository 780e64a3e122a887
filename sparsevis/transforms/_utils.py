"""Shared validation helpers for the ray transforms (private)."""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import Any

import torch
from tensordict.utils import NestedKey
from torchrl.data import TensorSpec

#: The sensor range of the paper (Sec. II-B): 0.1 m to 8 m, as for an Intel RealSense D435.
DEFAULT_LOW = 0.1
DEFAULT_HIGH = 8.0
DEFAULT_RAY_KEY = "rays"


def _as_real(name: str, value: Any) -> float:
    """Returns ``value`` as a finite Python float, or raises naming ``name`` and the value."""
    if isinstance(value, torch.Tensor):
        if value.numel() != 1:
            raise TypeError(f"{name} must be a scalar, got a tensor of shape {tuple(value.shape)}.")
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}.")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}.")
    return value


def _check_range(low: Any, high: Any, *, what: str = "low/high") -> tuple[float, float]:
    """Validates a sensor range and returns it as two floats."""
    low = _as_real("low", low)
    high = _as_real("high", high)
    if low >= high:
        raise ValueError(f"{what}: low must be strictly lower than high, got low={low!r} and high={high!r}.")
    return low, high


def _norm_keys(keys: NestedKey | Sequence[NestedKey] | None, default: list) -> list:
    if keys is None:
        return list(default)
    if isinstance(keys, (str, tuple)):
        return [keys]
    return list(keys)


def _in_out_keys(in_keys, out_keys, who: str) -> tuple[list, list]:
    """``in_keys`` default to ``["rays"]``, ``out_keys`` to ``in_keys``; lengths must match."""
    in_keys = _norm_keys(in_keys, [DEFAULT_RAY_KEY])
    out_keys = _norm_keys(out_keys, in_keys)
    if len(out_keys) != len(in_keys):
        raise ValueError(f"{who}: in_keys and out_keys must have the same length, got {in_keys} and {out_keys}.")
    return in_keys, out_keys


def _num_rays(spec: TensorSpec, key_hint: str) -> int:
    """The number of rays of a ray spec: the size of its last dimension."""
    if len(spec.shape) == 0:
        raise ValueError(
            f"{key_hint}: the ray observation must have at least one dimension (the rays), "
            f"got a spec of shape {tuple(spec.shape)}."
        )
    return int(spec.shape[-1])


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


def _check_generator(generator: Any) -> torch.Generator | list[torch.Generator] | None:
    """``None``, one generator, or one per batch row (a non-empty sequence of generators)."""
    if generator is None or isinstance(generator, torch.Generator):
        return generator
    if isinstance(generator, (list, tuple)) and generator and all(isinstance(g, torch.Generator) for g in generator):
        return list(generator)
    raise TypeError(
        f"generator must be a torch.Generator, a non-empty sequence of them (one per batch "
        f"row) or None, got {generator!r}."
    )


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
