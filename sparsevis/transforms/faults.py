"""Per-step depth-sensor faults: RayDropout (no echo) and RaySpikes (a reflection's reading)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional

import torch
from tensordict.utils import NestedKey
from torchrl.data import Bounded, TensorSpec
from torchrl.envs.transforms import Transform

from sparsevis.schema.rules import Rule, check_rules
from sparsevis.torchrl_compat import _apply_to_composite, _set_missing_tolerance
from sparsevis.transforms._utils import (
    BOOL,
    FINITE,
    GENERATORS,
    LOW_BELOW_HIGH,
    KeyArgs,
    arg,
    _generators,
    _in_out_keys,
    _num_rays,
    _random,
    _scalar,
)

__all__ = ["RayDropout", "RaySpikes"]


@dataclass(frozen=True)
class StepFaultArgs(KeyArgs):
    """The arguments both per-step faults take."""

    p: float = arg(Rule(ge=0, le=1))
    enabled: bool = arg(BOOL)
    generator: Optional[Any] = arg(GENERATORS)


@dataclass(frozen=True)
class DropoutArgs(StepFaultArgs):
    fill: Optional[float] = arg(FINITE)


@dataclass(frozen=True)
class SpikesArgs(StepFaultArgs):
    low: float = arg(FINITE)
    high: float = arg(FINITE)

    RELATIONS = (*StepFaultArgs.RELATIONS, LOW_BELOW_HIGH)


class _StepFault(Transform):
    """Each ray of each step is replaced with probability ``p`` by :meth:`_replacement`; the
    output spec is the input's with its bounds widened to hold the replacements."""

    def __init__(self, p, enabled, generator, in_keys, out_keys) -> None:
        super().__init__(**_in_out_keys(in_keys, out_keys))
        self.register_buffer("p", torch.tensor(float(_scalar(p))))
        self.enabled = enabled
        self.generator = _generators(generator)

    def _replacement(self, obs: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def _value_range(self, spec: TensorSpec | None) -> tuple[float, float]:
        raise NotImplementedError

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        _num_rays(type(self).__name__, obs.shape, dtype=obs.dtype)
        if not self.enabled or float(self.p) == 0.0:  # the identity, no random number drawn
            return obs
        hit = _random(torch.rand, obs.shape, self.generator, obs.device) < self.p.to(obs.device)
        return torch.where(hit, self._replacement(obs), obs)

    def _reset(self, tensordict, tensordict_reset):
        with _set_missing_tolerance(self, True):  # a reset without the key (e.g. a partial one)
            return self._call(tensordict_reset)

    @_apply_to_composite
    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        _num_rays(type(self).__name__, observation_spec.shape, dtype=observation_spec.dtype)
        low, high = self._value_range(observation_spec)
        if not isinstance(observation_spec, Bounded):
            return observation_spec
        space = observation_spec.space
        return Bounded(
            low=torch.clamp(space.low, max=low),
            high=torch.clamp(space.high, min=high),
            shape=observation_spec.shape,
            dtype=observation_spec.dtype,
            device=observation_spec.device,
        )


class RayDropout(_StepFault):
    """Replaces each ray of each step, with probability ``p``, by ``fill``: a time-of-flight
    sensor that gets no echo (a dark, shiny or distant surface) reports its maximum range.

    Args:
        p (float): probability in ``[0, 1]`` per ray and step; 0 is the identity.

    Keyword Args:
        fill (float, optional): the reading of a dropped ray (m). Defaults to the input spec's
            upper bound (the sensor's maximum range, e.g. 8 m after :class:`RayClip`); refused
            with a clear error where the transform meets an unbounded spec without ``fill``, or
            is called outside an env without one.
        enabled (bool): whether rays are dropped. Defaults to ``True``.
        generator (torch.Generator or sequence of them, optional): private RNG; one per batch
            row makes a row's drops independent of its batch (see :class:`RayNoise`).
        in_keys, out_keys (list of NestedKeys): entries to corrupt (default ``["rays"]``) and
            where to write them (default ``in_keys``).

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import RayDropout
        >>> td = TensorDict(rays=torch.full((2, 11), 1.0), batch_size=[2])
        >>> RayDropout(1.0, fill=8.0)(td)["rays"][0, :3]
        tensor([8., 8., 8.])
    """

    def __init__(
        self,
        p: float,
        *,
        fill: float | None = None,
        enabled: bool = True,
        generator: torch.Generator | Sequence[torch.Generator] | None = None,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        keys = _in_out_keys(in_keys, out_keys)
        args = dict(p=_scalar(p), fill=_scalar(fill), enabled=enabled, generator=generator)
        check_rules(DropoutArgs, {**args, **keys}, "RayDropout")
        super().__init__(p, enabled, generator, in_keys, out_keys)
        self.register_buffer("fill", None if fill is None else torch.tensor(float(_scalar(fill))))

    def _value_range(self, spec: TensorSpec | None) -> tuple[float, float]:
        if self.fill is None:
            if not isinstance(spec, Bounded):
                raise ValueError(
                    "RayDropout.fill=None takes the sensor's maximum range from the input spec's upper bound, "
                    f"but the input spec is {'unbounded' if spec is not None else 'unknown'}; give fill= "
                    "(metres) or put a RayClip first"
                )
            self.fill = spec.space.high.reshape(-1)[0].detach().clone().to(torch.get_default_dtype())
        value = float(self.fill)
        return value, value

    def _replacement(self, obs: torch.Tensor) -> torch.Tensor:
        if self.fill is None:  # a copy of the transform (a batched env's worker) meets its env here
            parent = self.parent
            spec = None if parent is None else parent.observation_spec.get(self.in_keys[0], None)
            self._value_range(spec)  # takes the spec's upper bound, or raises naming fill=
        return self.fill.to(device=obs.device, dtype=obs.dtype).expand_as(obs)

    def __repr__(self) -> str:
        fill = None if self.fill is None else float(self.fill)
        return f"RayDropout(p={float(self.p):g}, fill={fill}, enabled={self.enabled}, in_keys={self.in_keys})"


class RaySpikes(_StepFault):
    """Replaces each ray of each step, with probability ``p``, by a reading uniform in
    ``[low, high]``: the spurious returns of a reflection or of multipath.

    Args:
        p (float): probability in ``[0, 1]`` per ray and step; 0 is the identity.
        low, high (float): the range of a spike (m), ``low < high``.

    Keyword Args:
        enabled, generator, in_keys, out_keys: as :class:`RayDropout`'s.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import RaySpikes
        >>> out = RaySpikes(1.0, 0.1, 0.3)(TensorDict(rays=torch.full((11,), 5.0)))["rays"]
        >>> bool(((out >= 0.1) & (out <= 0.3)).all())
        True
    """

    def __init__(
        self,
        p: float,
        low: float,
        high: float,
        *,
        enabled: bool = True,
        generator: torch.Generator | Sequence[torch.Generator] | None = None,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        keys = _in_out_keys(in_keys, out_keys)
        args = dict(p=_scalar(p), low=_scalar(low), high=_scalar(high), enabled=enabled, generator=generator)
        check_rules(SpikesArgs, {**args, **keys}, "RaySpikes")
        super().__init__(p, enabled, generator, in_keys, out_keys)
        self.register_buffer("low", torch.tensor(float(_scalar(low))))
        self.register_buffer("high", torch.tensor(float(_scalar(high))))

    def _value_range(self, spec: TensorSpec | None) -> tuple[float, float]:
        return float(self.low), float(self.high)

    def _replacement(self, obs: torch.Tensor) -> torch.Tensor:
        u = _random(torch.rand, obs.shape, self.generator, obs.device, obs.dtype)
        low, high = self.low.to(obs.device, obs.dtype), self.high.to(obs.device, obs.dtype)
        return low + u * (high - low)

    def __repr__(self) -> str:
        return (
            f"RaySpikes(p={float(self.p):g}, low={float(self.low):g}, high={float(self.high):g}, "
            f"enabled={self.enabled}, in_keys={self.in_keys})"
        )
