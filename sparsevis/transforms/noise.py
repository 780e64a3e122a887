"""RayNoise: additive Gaussian measurement noise on ray distances."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torch import nn
from torchrl.data import Bounded, TensorSpec, Unbounded
from torchrl.envs.transforms import Transform

from sparsevis.schema.rules import check_rules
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
    _sensor_range,
)

__all__ = ["RayNoise", "set_ray_noise"]


def _float64(std: Any) -> torch.Tensor | None:
    """``std`` as a float64 tensor (so that messages quote it as given), ``None`` if it is not numbers."""
    if isinstance(std, bool) or (isinstance(std, torch.Tensor) and std.dtype == torch.bool):
        return None
    try:
        return torch.as_tensor(std, dtype=torch.float64).detach().clone()
    except (TypeError, ValueError, RuntimeError):
        return None


def _is_std(std: Any) -> bool:
    t = _float64(std)
    return (
        t is not None
        and (t.ndim == 0 or (t.ndim == 1 and len(t) > 0))
        and bool(torch.isfinite(t).all() and (t >= 0).all())
    )


def _is_pair(clip: Any) -> bool:
    return isinstance(clip, Sequence) and not isinstance(clip, (str, bytes)) and len(clip) == 2


#: A noise level: finite, >= 0, one for all rays or one per ray.
STD = Predicate("a finite number >= 0 (metres) or a non-empty 1-D sequence of them (one per ray)", _is_std)


@dataclass(frozen=True)
class NoiseArgs(KeyArgs):
    """RayNoise's arguments (``clip``'s range: ``ClipArgs``)."""

    std: Any = arg(STD)
    clip: Optional[Any] = arg(Predicate("a (low, high) pair", _is_pair))
    enabled: bool = arg(BOOL)
    generator: Optional[Any] = arg(GENERATORS)


@dataclass(frozen=True)
class SetNoiseArgs:
    """set_ray_noise's arguments: ``None`` leaves a value unchanged."""

    std: Optional[Any] = arg(STD)
    enabled: Optional[bool] = arg(BOOL)


def _as_std(std: Any) -> torch.Tensor:
    """``std`` (a number, or one per ray) as a float tensor, refused unless finite and >= 0."""
    check_rules(NoiseArgs, {"std": std}, "RayNoise")
    return _float64(std).to(torch.get_default_dtype())


def _per_ray(std: torch.Tensor) -> int | None:
    """How many rays a per-ray ``std`` has values for (``None``: one ``std`` for all)."""
    return std.numel() if std.ndim == 1 else None


class RayNoise(Transform):
    """Adds zero-mean Gaussian noise of standard deviation ``std`` (metres) to ray distances.

    This is the paper's noise study (Table IV, :math:`\\sigma_n` = 0.01-0.15 m): noise
    is drawn independently for every ray of every step and every batch element.

    **Re-clipping.** With ``clip=(low, high)`` the noisy distances are clipped back into
    the sensor range (``NaN`` and ``+inf`` become ``high``, as in :class:`RayClip`) and
    the spec is ``Bounded(low, high)``; with ``clip=None`` (default) the output spec is
    ``Unbounded`` even if the input was bounded, since noise can leave any range.

    **Randomness and seeding.** By default the noise is drawn from torch's global RNG,
    like torchrl's own random transforms. This is deliberate: ``ParallelEnv.set_seed``
    calls ``torch.manual_seed(seed_i)`` in every worker with a different ``seed_i``, so
    the noise inside the workers is reproducible from the environment's seed and
    different between workers. In one process (a single env, a ``SerialEnv``, or a
    ``RayNoise`` placed outside the batched env) the workers draw one after the other
    from the same stream, so they differ too, and reproducibility comes from
    ``torch.manual_seed(seed)``: ``TransformedEnv.set_seed`` only seeds the base env and
    never reaches the transforms, so call both. A private ``generator`` can be passed
    to isolate the noise from the global stream (e.g. for replay-buffer augmentation);
    do not pass one to a transform that is copied into ``ParallelEnv`` workers: each
    worker receives a pickled copy of the same generator state and draws the *same*
    noise.

    **Switching noise off.** Set ``transform.enabled = False`` (or ``transform.std = 0``)
    to evaluate without noise, and back to re-enable, without rebuilding the pipeline.
    ``std`` can be reassigned (validated) to sweep noise levels. When disabled or when
    ``std`` is zero no random numbers are drawn and the input is returned unchanged,
    except for the re-clip if ``clip`` is set (a no-op on distances already inside the
    range, which is what the spec promises). The policy's exploration mode is
    deliberately *not* used as a switch: the paper evaluates deterministic policies
    *with* sensor noise. For transforms inside ``ParallelEnv`` workers use
    ``penv.transform.apply(set_ray_noise(enabled=False))``.

    Args:
        std (float or sequence of floats): noise standard deviation in metres; a scalar,
            or one value per ray (the length must equal the key's last dimension).

    Keyword Args:
        clip (tuple of two floats, optional): ``(low, high)`` sensor range to re-clip to
            after adding noise, e.g. ``(0.1, 8.0)``. Defaults to ``None`` (no re-clip).
        enabled (bool): whether noise is added. Defaults to ``True``.
        generator (torch.Generator or sequence of them, optional): private RNG; a sequence
            holds one generator per batch row (row ``i`` of the first dimension draws from the
            ``i``-th only, so a row's noise does not depend on its batch). Defaults to ``None``
            (torch's global RNG, see above).
        in_keys (list of NestedKeys): entries to perturb. Defaults to ``["rays"]``.
        out_keys (list of NestedKeys): where to write the result. Defaults to ``in_keys``.

    Raises:
        ValueError: (``sparsevis.schema.ConfigError``) if ``std`` is not numbers, is negative or
            not finite, if ``clip`` is not a valid range, ``enabled`` not a bool, or (when the
            transform meets its parent env) if a per-ray ``std`` does not have one value per ray.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import RayNoise
        >>> noise = RayNoise(0.05, clip=(0.1, 8.0))
        >>> td = TensorDict(rays=torch.full((4, 11), 2.0), batch_size=[4])
        >>> _ = torch.manual_seed(0)
        >>> out = noise(td.clone())["rays"]
        >>> bool((out != 2.0).all()), bool(((out - 2.0).abs() < 0.5).all())
        (True, True)
        >>> noise.enabled = False
        >>> bool((noise(td.clone())["rays"] == 2.0).all())
        True
    """

    def __init__(
        self,
        std: float | Sequence[float] | torch.Tensor,
        *,
        clip: tuple[float, float] | None = None,
        enabled: bool = True,
        generator: torch.Generator | Sequence[torch.Generator] | None = None,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        keys = _in_out_keys(in_keys, out_keys)
        check_rules(NoiseArgs, dict(std=std, clip=clip, enabled=enabled, generator=generator, **keys), "RayNoise")
        low, high = (None, None) if clip is None else _sensor_range("RayNoise.clip", *clip)
        super().__init__(**keys)
        self._ray_shape: tuple[int, ...] | None = None  # the observation's, once the spec is known
        self.std = std  # kept (and checked anew on reassignment) by __setattr__
        self.register_buffer("clip_low", None if low is None else torch.tensor(low))
        self.register_buffer("clip_high", None if high is None else torch.tensor(high))
        self.enabled = enabled
        self.generator = _generators(generator)

    # ``std`` is a buffer (saved in the state dict) that can be reassigned with any
    # valid value: ``noise.std = 0.05`` or ``noise.std = [0.01] * 11``.
    def __setattr__(self, name: str, value: Any) -> None:
        if name == "std":
            value = _as_std(value)
            shape = self.__dict__.get("_ray_shape")
            if shape is not None:
                _num_rays("RayNoise", shape, std=_per_ray(value))
            old = self._buffers.get("std") if "_buffers" in self.__dict__ else None
            if old is not None:
                value = value.to(old.device)
                self._buffers["std"] = value
                return
            self.register_buffer("std", value)
            return
        super().__setattr__(name, value)

    @property
    def clip(self) -> tuple[float, float] | None:
        """The re-clip range ``(low, high)``, or ``None``."""
        if self.clip_low is None:
            return None
        return (self.clip_low.item(), self.clip_high.item())

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        std = self.std
        if std.ndim == 1:  # a scalar std also noises a scalar observation
            _num_rays("RayNoise", obs.shape, std=_per_ray(std))
        if self.enabled and bool((std > 0).any()):
            noise = _random(torch.randn, obs.shape, self.generator, obs.device, obs.dtype)
            obs = obs + noise * std.to(device=obs.device, dtype=obs.dtype)
        if self.clip_low is not None:
            obs = _clip_distances(obs, self.clip_low, self.clip_high)
        return obs

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        with _set_missing_tolerance(self, True):
            tensordict_reset = self._call(tensordict_reset)
        return tensordict_reset

    @_apply_to_composite
    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        _num_rays("RayNoise", observation_spec.shape, dtype=observation_spec.dtype, std=_per_ray(self.std))
        self.__dict__["_ray_shape"] = tuple(observation_spec.shape)
        kwargs = dict(shape=observation_spec.shape, dtype=observation_spec.dtype, device=observation_spec.device)
        if self.clip_low is not None:
            return Bounded(
                low=self.clip_low.to(observation_spec.dtype), high=self.clip_high.to(observation_spec.dtype), **kwargs
            )
        return Unbounded(**kwargs)

    def __repr__(self) -> str:
        std = self.std.item() if self.std.ndim == 0 else self.std.tolist()
        return (
            f"{type(self).__name__}(std={std}, clip={self.clip}, enabled={self.enabled}, "
            f"in_keys={self.in_keys}, out_keys={self.out_keys})"
        )


class set_ray_noise:  # noqa: N801 - used like a function
    """Picklable callable that sets ``std`` and/or ``enabled`` on every :class:`RayNoise` of a module tree.

    Use it with :meth:`torch.nn.Module.apply`, which also reaches transforms inside
    ``ParallelEnv`` workers through torchrl's attribute dispatch.

    Keyword Args:
        std (float or sequence of floats, optional): new noise level; unchanged if ``None``.
        enabled (bool, optional): new on/off state; unchanged if ``None``.

    Examples:
        >>> from torchrl.envs import Compose
        >>> from sparsevis.transforms import RayClip, RayNoise, set_ray_noise
        >>> pipe = Compose(RayClip(), RayNoise(0.03, clip=(0.1, 8.0)))
        >>> _ = pipe.apply(set_ray_noise(enabled=False))
        >>> pipe[1].enabled
        False
        >>> _ = pipe.apply(set_ray_noise(std=0.11, enabled=True))
        >>> round(pipe[1].std.item(), 2), pipe[1].enabled
        (0.11, True)
    """

    def __init__(self, *, std: float | Sequence[float] | None = None, enabled: bool | None = None) -> None:
        check_rules(SetNoiseArgs, {"std": std, "enabled": enabled}, "set_ray_noise")
        self.std = std
        self.enabled = enabled

    def __call__(self, module: nn.Module) -> None:
        if isinstance(module, RayNoise):
            if self.std is not None:
                module.std = self.std
            if self.enabled is not None:
                module.enabled = self.enabled

    def __repr__(self) -> str:
        return f"set_ray_noise(std={self.std!r}, enabled={self.enabled!r})"
