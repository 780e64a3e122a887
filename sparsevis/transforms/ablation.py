"""RayAblation: force chosen (or random) rays to a fill value."""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Optional

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Bounded, TensorSpec
from torchrl.envs.transforms import Transform

from sparsevis.schema.rules import Relation, Rule, check_rules
from sparsevis.torchrl_compat import _apply_to_composite, _set_missing_tolerance
from sparsevis.transforms._utils import (
    DEFAULT_LOW,
    FINITE,
    GENERATORS,
    KeyArgs,
    Predicate,
    arg,
    _generators,
    _in_out_keys,
    _num_rays,
    _scalar,
)
from sparsevis.transforms._utils import _random as _draw_random

__all__ = ["RayAblation"]


def _is_bool(x: Any) -> bool:
    return isinstance(x, bool) or type(x).__name__ == "bool_"  # numpy.bool_


def _entries(selection: Any, *, one: bool) -> list | None:
    """The entries of a ray selection, flat: a 1-D tensor's or a sequence's; where ``one`` entry
    alone selects rays (``rays=8``), also a 0-D tensor's or a single value's. ``None``: no selection."""
    if isinstance(selection, torch.Tensor):
        return selection.reshape(-1).tolist() if selection.ndim == 1 or (one and selection.ndim == 0) else None
    if isinstance(selection, (str, bytes)):
        return None
    if isinstance(selection, Sequence):
        return list(selection)
    return [selection] if one else None


def _is_ray_numbers(rays: Any) -> bool:
    entries = _entries(rays, one=True)
    return (
        entries is not None
        and all(isinstance(r, numbers.Integral) and not _is_bool(r) and r >= 1 for r in entries)
        and len(set(entries)) == len(entries)
    )


def _is_mask(mask: Any) -> bool:
    entries = _entries(mask, one=False)
    return bool(entries) and all(map(_is_bool, entries))


@dataclass(frozen=True)
class AblationArgs(KeyArgs):
    """RayAblation's arguments. Two ways of choosing rays, read apart by their types (``rays=[0, 1]``
    is not a mask); what the number of rays decides: ``RayObservation``."""

    rays: Optional[Any] = arg(
        Predicate(
            "1-based ray numbers (ray 1 points straight down): one integer >= 1, or distinct ones "
            "in a sequence or a 1-D tensor (a boolean mask is passed as mask=)",
            _is_ray_numbers,
        )
    )
    mask: Optional[Any] = arg(
        Predicate(
            "booleans (True = ablated), one per ray, in a non-empty sequence or a 1-D tensor "
            "(1-based ray numbers are passed as rays=)",
            _is_mask,
        )
    )
    fill: float = arg(FINITE)
    p: float = arg(Rule(ge=0, le=1))
    resample: str = arg(Rule(choices=("episode", "step")))
    generator: Optional[Any] = arg(GENERATORS)

    RELATIONS = (
        *KeyArgs.RELATIONS,
        Relation(
            ("rays", "mask"),
            lambda rays, mask: rays is None or mask is None,
            "pass either rays= (1-based ray numbers) or mask= (booleans), not both; got {rays} and {mask}",
        ),
    )


class RayAblation(Transform):
    """Forces chosen rays to a fill value, and optionally drops random rays.

    This is the paper's ablation study (Sec. III-C): "one or more rays were forcefully
    set to the minimum allowed threshold", i.e. 0.1 m, the lower end of the sensor range.

    **Choosing rays.** Exactly one convention per argument:

    * ``rays``: the paper's **1-based** ray numbers (ray 1 points straight down, ray 11
      is the farthest forward). ``rays=[8, 9, 10, 11]`` ablates indices 7-10 of the last
      dimension. ``0``, negative numbers, duplicates, non-integers and booleans are refused.
    * ``mask``: a **boolean** sequence/tensor with one entry per ray, ``True`` = ablated.
      Integers are refused (a ``[0, 1]`` list is ambiguous between numbers and a mask).

    Passing both is refused. Ray numbers above the number of rays ``N`` and masks whose
    length differs from ``N`` (the key's last dimension) are refused as soon as ``N`` is
    known: when the transform meets its parent env (``transform_observation_spec``) or,
    without env, on the first tensor it sees.

    **Random ablation** (robustness training): with ``p > 0`` each ray of each batch
    element is additionally dropped with probability ``p``. With ``resample="episode"``
    (default) the random mask is drawn at reset and kept for the whole episode (only the
    batch elements that are reset get a new mask on a partial reset); with
    ``resample="step"`` it is redrawn at every step. Outside an environment (``forward``,
    e.g. on a replay-buffer sample) there are no episode boundaries and every call draws
    a fresh mask. Random masks use torch's global RNG unless ``generator`` is given, with
    the same seeding behaviour as :class:`RayNoise`. With environments that reset
    *natively* inside ``step`` (torchrl's ``_torchrl_native_autoreset``, e.g. some
    vectorised simulators) the first observation of an auto-reset episode comes out of
    ``step`` with the previous episode's mask; the new mask applies from its next step.

    The output spec is the input spec, with its bounds widened to include ``fill`` if
    the input spec is ``Bounded`` (no widening with the default fill after a ``RayClip``).

    Args:
        rays (int or sequence of ints, optional): 1-based ray numbers to ablate.

    Keyword Args:
        mask (sequence of bools or bool tensor, optional): ``True`` for each ray to ablate.
        fill (float): value written into ablated rays, in metres. Defaults to ``0.1``
            (:class:`RayClip`'s default minimum, as in the paper).
        p (float): probability in ``[0, 1]`` of dropping each ray at random. Defaults to 0.
        resample (str): ``"episode"`` or ``"step"``: when the random mask is redrawn.
        generator (torch.Generator or sequence of them, optional): private RNG for the random
            mask; a sequence holds one generator per batch row (see :class:`RayNoise`).
        in_keys (list of NestedKeys): entries to ablate. Defaults to ``["rays"]``.
        out_keys (list of NestedKeys): where to write the result. Defaults to ``in_keys``.

    Raises:
        ValueError: (``sparsevis.schema.ConfigError``) for ``rays`` that are not distinct
            integers >= 1 (booleans included), a ``mask`` that is not booleans, both given,
            ``p`` outside ``[0, 1]``, a ``fill`` that is not a finite number or an unknown
            ``resample``; once ``N`` is known, for a ray number above ``N`` or a mask of
            another length.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import RayAblation
        >>> ablate = RayAblation(rays=[8, 9, 10, 11])  # the paper's forward rays
        >>> td = TensorDict(rays=torch.arange(1.0, 12.0))
        >>> ablate(td)["rays"]
        tensor([1.0000, 2.0000, 3.0000, 4.0000, 5.0000, 6.0000, 7.0000, 0.1000, 0.1000, 0.1000,
                0.1000])
        >>> RayAblation(mask=[False] * 7 + [True] * 4).ray_numbers
        [8, 9, 10, 11]
    """

    def __init__(
        self,
        rays: int | Sequence[int] | torch.Tensor | None = None,
        *,
        mask: Sequence[bool] | torch.Tensor | None = None,
        fill: float = DEFAULT_LOW,
        p: float = 0.0,
        resample: str = "episode",
        generator: torch.Generator | Sequence[torch.Generator] | None = None,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        keys = _in_out_keys(in_keys, out_keys)
        args = dict(rays=rays, mask=mask, fill=_scalar(fill), p=_scalar(p), resample=resample, generator=generator)
        check_rules(AblationArgs, {**args, **keys}, "RayAblation")
        super().__init__(**keys)
        if mask is not None:
            mask_list = [bool(m) for m in _entries(mask, one=False)]
            index = [i for i, m in enumerate(mask_list) if m]
            self._mask_len: int | None = len(mask_list)
            self._max_ray: int | None = None
        else:
            index = [int(r) - 1 for r in ([] if rays is None else _entries(rays, one=True))]
            self._mask_len = None
            self._max_ray = max(index) + 1 if index else None
        self.register_buffer("ray_index", torch.tensor(sorted(index), dtype=torch.long))
        self.register_buffer("fill", torch.tensor(float(args["fill"])))
        self.register_buffer("p", torch.tensor(float(args["p"])))
        self.resample = resample
        self.generator = _generators(generator)
        # Per-key random masks of the running episodes (resample="episode").
        self._episode_masks: dict = {}

    @property
    def ray_numbers(self) -> list[int]:
        """The fixed ablated rays as sorted 1-based ray numbers."""
        return [i + 1 for i in self.ray_index.tolist()]

    # -- core op ----------------------------------------------------------------
    @property
    def _random(self) -> bool:
        return bool(self.p > 0)

    def _draw(self, obs: torch.Tensor) -> torch.Tensor:
        u = _draw_random(torch.rand, obs.shape, self.generator, obs.device)
        return u < self.p.to(obs.device)

    def _ablate(self, obs: torch.Tensor, random_mask: torch.Tensor | None) -> torch.Tensor:
        _num_rays("RayAblation", obs.shape, mask=self._mask_len, ray=self._max_ray)
        fill = self.fill.to(device=obs.device, dtype=obs.dtype)
        index = self.ray_index.to(obs.device)
        if random_mask is None:
            if index.numel() == 0:
                return obs
            return obs.index_fill(-1, index, fill)
        if index.numel():
            random_mask = random_mask.index_fill(-1, index, True)
        return torch.where(random_mask, fill, obs)

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        # forward() path (no env, e.g. a replay-buffer sample): a fresh mask per call.
        return self._ablate(obs, self._draw(obs) if self._random else None)

    def _episode_mask(self, key: NestedKey, obs: torch.Tensor) -> torch.Tensor:
        mask = self._episode_masks.get(key)
        if mask is None or mask.shape != obs.shape or mask.device != obs.device:
            mask = self._draw(obs)
            self._episode_masks[key] = mask
        return mask

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        for in_key, out_key in zip(self.in_keys, self.out_keys):
            value = next_tensordict.get(in_key, default=None)
            if value is None:
                if not self.missing_tolerance:
                    raise KeyError(f"{self}: '{in_key}' not found in tensordict {next_tensordict}")
                continue
            if not self._random:
                random_mask = None
            elif self.resample == "step":
                random_mask = self._draw(value)
            else:
                random_mask = self._episode_mask(in_key, value)
            next_tensordict.set(out_key, self._ablate(value, random_mask))
        return next_tensordict

    @staticmethod
    def _reset_flags(tensordict: TensorDictBase, batch_shape: torch.Size) -> torch.Tensor | None:
        """Which elements of ``batch_shape`` start a new episode (``None``: all of them)."""
        flags = None
        nd = tensordict.batch_dims
        for key in tensordict.keys(True, True):
            last = key if isinstance(key, str) else key[-1]
            if last != "_reset":
                continue
            r = tensordict.get(key)
            r = r.reshape(*r.shape[:nd], -1).any(-1) if r.ndim > nd else r
            flags = r if flags is None else flags | r
        if flags is None:
            return None
        while flags.ndim < len(batch_shape):
            flags = flags.unsqueeze(-1)
        return flags.expand(batch_shape)

    def _resample_episode_masks(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> None:
        """Draws new random masks for the batch elements that start an episode."""
        if not (self._random and self.resample == "episode"):
            return
        for in_key in self.in_keys:
            value = tensordict_reset.get(in_key, default=None)
            if value is None or value.ndim == 0:
                continue
            new = self._draw(value)
            old = self._episode_masks.get(in_key)
            flags = self._reset_flags(tensordict, value.shape[:-1])
            if flags is not None and old is not None and old.shape == new.shape and old.device == new.device:
                new = torch.where(flags.unsqueeze(-1).to(new.device), new, old)
            self._episode_masks[in_key] = new

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        self._resample_episode_masks(tensordict, tensordict_reset)
        with _set_missing_tolerance(self, True):
            tensordict_reset = self._call(tensordict_reset)
        return tensordict_reset

    def _reset_on_native_autoreset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        # The env already returned (and this transform already ablated, in _step) the
        # first observation of the new episodes: new masks apply from their next step.
        self._resample_episode_masks(tensordict, tensordict_reset)
        return tensordict_reset

    @_apply_to_composite
    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        _num_rays(
            "RayAblation", observation_spec.shape, dtype=observation_spec.dtype, mask=self._mask_len, ray=self._max_ray
        )
        if isinstance(observation_spec, Bounded) and (self.ray_index.numel() or self._random):
            fill = self.fill.to(observation_spec.dtype)
            low = torch.minimum(observation_spec.space.low, fill.to(observation_spec.space.low.device))
            high = torch.maximum(observation_spec.space.high, fill.to(observation_spec.space.high.device))
            if not (torch.equal(low, observation_spec.space.low) and torch.equal(high, observation_spec.space.high)):
                return Bounded(
                    low=low,
                    high=high,
                    shape=observation_spec.shape,
                    dtype=observation_spec.dtype,
                    device=observation_spec.device,
                )
        return observation_spec

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(rays={self.ray_numbers}, fill={self.fill.item():g}, p={self.p.item():g}, "
            f"resample={self.resample!r}, in_keys={self.in_keys}, out_keys={self.out_keys})"
        )
