"""Per-episode depth-sensor faults: RayBias, RayScale (a unit's calibration error), RayStuck (a
ray that keeps its first reading) and RayLatency (readings that arrive late)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Bounded, TensorSpec, Unbounded
from torchrl.envs.transforms import Transform

from sparsevis.schema.rules import Rule, check_rules
from sparsevis.torchrl_compat import _apply_to_composite, _set_missing_tolerance
from sparsevis.transforms._utils import (
    BOOL,
    GENERATORS,
    KeyArgs,
    Predicate,
    arg,
    _clip_distances,
    _generators,
    _in_out_keys,
    _num_rays,
    _random,
    _scalar,
    _sensor_range,
)

__all__ = ["RayBias", "RayLatency", "RayScale", "RayStuck"]

State = dict[str, torch.Tensor]


def _is_pair(clip: Any) -> bool:
    return isinstance(clip, Sequence) and not isinstance(clip, (str, bytes)) and len(clip) == 2


@dataclass(frozen=True)
class EpisodeFaultArgs(KeyArgs):
    enabled: bool = arg(BOOL)
    generator: Optional[Any] = arg(GENERATORS)


@dataclass(frozen=True)
class CalibrationArgs(EpisodeFaultArgs):
    std: float = arg(Rule(ge=0))
    clip: Optional[Any] = arg(Predicate("a (low, high) pair", _is_pair))


@dataclass(frozen=True)
class StuckArgs(EpisodeFaultArgs):
    p: float = arg(Rule(ge=0, le=1))


@dataclass(frozen=True)
class LatencyArgs(EpisodeFaultArgs):
    steps: int = arg(Rule(ge=0, integer=True))


def delay_line(obs: torch.Tensor, length: int) -> torch.Tensor:
    """A delay line of ``length`` readings, all ``obs`` (an episode's first reading), along a new
    last dimension, oldest first."""
    return obs.unsqueeze(-1).repeat(*([1] * obs.ndim), length)


def pushed(line: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
    """``line`` with its oldest reading dropped and ``obs`` appended as the newest."""
    return torch.cat([line[..., 1:], obs.unsqueeze(-1)], dim=-1)


def _reset_flags(tensordict: TensorDictBase | None, batch_shape: torch.Size) -> torch.Tensor | None:
    """Which elements of ``batch_shape`` start an episode (``None``: all of them)."""
    from sparsevis.transforms.ablation import RayAblation

    return None if tensordict is None else RayAblation._reset_flags(tensordict, batch_shape)


def _where(flags: torch.Tensor, new: State, old: State) -> State:
    """``new`` where ``flags`` (the batch's leading dimensions), ``old`` elsewhere."""
    out = {}
    for key, value in new.items():
        f = flags.to(value.device).reshape(*flags.shape, *([1] * (value.ndim - flags.ndim)))
        out[key] = torch.where(f, value, old[key])
    return out


class _EpisodeFault(Transform):
    """A fault whose state (:meth:`_new_state`) is drawn at each episode's start, per batch element
    (only the elements a partial reset restarts), and kept during the episode. Outside an env
    (``forward``: a replay-buffer sample) every call is an episode of its own."""

    def __init__(self, enabled: bool, generator: Any, in_keys, out_keys) -> None:
        super().__init__(**_in_out_keys(in_keys, out_keys))
        self.enabled = enabled
        self.generator = _generators(generator)
        self._states: dict[Any, State] = {}

    def _new_state(self, obs: torch.Tensor) -> State:
        raise NotImplementedError

    def _corrupt(self, obs: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        raise NotImplementedError

    def _faulty(self, obs: torch.Tensor, state: State | None) -> tuple[torch.Tensor, State | None]:
        _num_rays(type(self).__name__, obs.shape, dtype=obs.dtype)
        if not self.enabled:
            return obs, state
        if state is None or next(iter(state.values())).shape[: obs.ndim] != obs.shape:
            state = self._new_state(obs)
        return self._corrupt(obs, state)

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        return self._faulty(obs, None)[0]

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        for in_key, out_key in zip(self.in_keys, self.out_keys):
            value = next_tensordict.get(in_key, default=None)
            if value is None:
                if not self.missing_tolerance:
                    raise KeyError(f"{self}: '{in_key}' not found in tensordict {next_tensordict}")
                continue
            out, self._states[in_key] = self._faulty(value, self._states.get(in_key))
            next_tensordict.set(out_key, out)
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        for in_key in self.in_keys:
            value = tensordict_reset.get(in_key, default=None)
            if value is None or not self.enabled:
                continue
            new, old = self._new_state(value), self._states.get(in_key)
            flags = _reset_flags(tensordict, value.shape[:-1])
            same = old is not None and all(old[k].shape == v.shape for k, v in new.items())
            self._states[in_key] = _where(flags, new, old) if flags is not None and same else new
        with _set_missing_tolerance(self, True):
            return self._call(tensordict_reset)

    @_apply_to_composite
    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        _num_rays(type(self).__name__, observation_spec.shape, dtype=observation_spec.dtype)
        return observation_spec


class _Calibration(_EpisodeFault):
    """A per-episode, per-ray error of each unit, optionally re-clipped to the sensor range."""

    def __init__(self, std, clip, enabled, generator, in_keys, out_keys, who: str) -> None:
        keys = _in_out_keys(in_keys, out_keys)
        check_rules(
            CalibrationArgs, dict(std=_scalar(std), clip=clip, enabled=enabled, generator=generator, **keys), who
        )
        super().__init__(enabled, generator, in_keys, out_keys)
        self.register_buffer("std", torch.tensor(float(_scalar(std))))
        low, high = (None, None) if clip is None else _sensor_range(f"{who}.clip", *clip)
        self.register_buffer("clip_low", None if low is None else torch.tensor(low))
        self.register_buffer("clip_high", None if high is None else torch.tensor(high))

    def _error(self, obs: torch.Tensor) -> torch.Tensor:
        n = _random(torch.randn, obs.shape, self.generator, obs.device, obs.dtype)
        return n * self.std.to(device=obs.device, dtype=obs.dtype)

    def _clipped(self, obs: torch.Tensor) -> torch.Tensor:
        return obs if self.clip_low is None else _clip_distances(obs, self.clip_low, self.clip_high)

    @_apply_to_composite
    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        _num_rays(type(self).__name__, observation_spec.shape, dtype=observation_spec.dtype)
        kwargs = dict(shape=observation_spec.shape, dtype=observation_spec.dtype, device=observation_spec.device)
        if self.clip_low is not None:
            return Bounded(low=self.clip_low.to(kwargs["dtype"]), high=self.clip_high.to(kwargs["dtype"]), **kwargs)
        return Unbounded(**kwargs)  # an error can leave any range


class RayBias(_Calibration):
    """Adds to each ray a per-episode offset drawn at reset from N(0, ``std``²) (m), constant
    within the episode: a unit's distance bias.

    Args:
        std (float): the offsets' standard deviation (m); 0 is the identity.

    Keyword Args:
        clip (tuple of two floats, optional): the sensor range to re-clip to (the spec is then
            ``Bounded``); ``None``: no re-clip, an ``Unbounded`` spec.
        enabled (bool): whether the offset is added. Defaults to ``True``.
        generator (torch.Generator or sequence of them, optional): private RNG; one per batch
            row makes a row's draws independent of its batch (see :class:`RayNoise`).
        in_keys, out_keys (list of NestedKeys): as :class:`RayNoise`'s.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import RayBias
        >>> out = RayBias(0.05)(TensorDict(rays=torch.full((11,), 2.0)))["rays"]
        >>> bool((out != 2.0).all())
        True
    """

    def __init__(
        self,
        std: float,
        *,
        clip: tuple[float, float] | None = None,
        enabled: bool = True,
        generator: torch.Generator | Sequence[torch.Generator] | None = None,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        super().__init__(std, clip, enabled, generator, in_keys, out_keys, "RayBias")

    def _new_state(self, obs: torch.Tensor) -> State:
        return {"bias": self._error(obs)}

    def _corrupt(self, obs: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        return self._clipped(obs + state["bias"].to(obs.dtype)), state


class RayScale(_Calibration):
    """Multiplies each ray by a per-episode gain ``1 + ε``, ε drawn at reset from N(0, ``std``²)
    and constant within the episode: a unit's scale error.

    Args:
        std (float): the gains' standard deviation (dimensionless); 0 is the identity.

    Keyword Args:
        clip, enabled, generator, in_keys, out_keys: as :class:`RayBias`'s.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import RayScale
        >>> out = RayScale(0.1, clip=(0.1, 8.0))(TensorDict(rays=torch.full((11,), 2.0)))["rays"]
        >>> bool(((out > 1.0) & (out < 3.0)).all())
        True
    """

    def __init__(
        self,
        std: float,
        *,
        clip: tuple[float, float] | None = None,
        enabled: bool = True,
        generator: torch.Generator | Sequence[torch.Generator] | None = None,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        super().__init__(std, clip, enabled, generator, in_keys, out_keys, "RayScale")

    def _new_state(self, obs: torch.Tensor) -> State:
        return {"gain": 1.0 + self._error(obs)}

    def _corrupt(self, obs: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        return self._clipped(obs * state["gain"].to(obs.dtype)), state


class RayStuck(_EpisodeFault):
    """With probability ``p`` per episode and ray, the ray keeps its first reading of the
    episode (a frozen pixel). The spec is the input's.

    Args:
        p (float): probability in ``[0, 1]`` per episode and ray; 0 is the identity.

    Keyword Args:
        enabled, generator, in_keys, out_keys: as :class:`RayBias`'s.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import RayStuck
        >>> RayStuck(1.0)(TensorDict(rays=torch.arange(11.0)))["rays"][:3]
        tensor([0., 1., 2.])
    """

    def __init__(
        self,
        p: float,
        *,
        enabled: bool = True,
        generator: torch.Generator | Sequence[torch.Generator] | None = None,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        keys = _in_out_keys(in_keys, out_keys)
        check_rules(StuckArgs, dict(p=_scalar(p), enabled=enabled, generator=generator, **keys), "RayStuck")
        super().__init__(enabled, generator, in_keys, out_keys)
        self.register_buffer("p", torch.tensor(float(_scalar(p))))

    def _new_state(self, obs: torch.Tensor) -> State:
        stuck = _random(torch.rand, obs.shape, self.generator, obs.device) < self.p.to(obs.device)
        return {"stuck": stuck, "first": obs.clone()}

    def _corrupt(self, obs: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        return torch.where(state["stuck"], state["first"].to(obs.dtype), obs), state


class RayLatency(_EpisodeFault):
    """The observation is the one from ``steps`` control steps earlier; at an episode's start
    the delay line holds that episode's first reading. The spec is the input's.

    Args:
        steps (int): the delay in control steps (>= 0); 0 is the identity.

    Keyword Args:
        enabled, in_keys, out_keys: as :class:`RayBias`'s (no randomness: no generator).

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import RayLatency
        >>> late = RayLatency(2)
        >>> state = late._new_state(torch.zeros(11))
        >>> outs = []
        >>> for t in range(4):
        ...     out, state = late._corrupt(torch.full((11,), float(t)), state)
        ...     outs.append(out[0].item())
        >>> outs
        [0.0, 0.0, 0.0, 1.0]
    """

    def __init__(
        self,
        steps: int,
        *,
        enabled: bool = True,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        keys = _in_out_keys(in_keys, out_keys)
        check_rules(LatencyArgs, dict(steps=steps, enabled=enabled, generator=None, **keys), "RayLatency")
        super().__init__(enabled, None, in_keys, out_keys)
        self.steps = int(steps)

    def _new_state(self, obs: torch.Tensor) -> State:
        return {"line": delay_line(obs, max(self.steps, 1))}

    def _corrupt(self, obs: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        if self.steps == 0:
            return obs, state
        line = state["line"].to(obs.dtype)
        return line[..., 0], {"line": pushed(line, obs)}
