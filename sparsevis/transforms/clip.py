"""RayClip: the sensor range of a depth sensor as a TorchRL transform."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict.utils import NestedKey
from torchrl.data import Bounded, TensorSpec
from torchrl.envs.transforms import ClipTransform

from sparsevis.schema.rules import check_rules
from sparsevis.torchrl_compat import _apply_to_composite
from sparsevis.transforms._utils import (
    DEFAULT_HIGH,
    DEFAULT_LOW,
    ClipArgs,
    RayObservation,
    _clip_distances,
    _in_out_keys,
    _scalar,
)

__all__ = ["RayClip"]


class RayClip(ClipTransform):
    """Clips ray distances to the range of a depth sensor, no-hit rays included.

    The paper's sensor model (Sec. II-B) clips every distance to the 0.1 m - 8 m range
    of commercial RGB-D cameras. A ray that hits nothing is reported by the environment
    as ``+inf``; ``NaN`` is treated as a no-hit too. Both map to ``high`` (the sensor
    reports "farther than its range"). ``-inf`` and distances below ``low`` map to ``low``.

    This is torchrl's :class:`~torchrl.envs.transforms.ClipTransform` with three
    differences, which is why it subclasses it rather than being used as is:

    * ``NaN`` becomes ``high`` (``torch.clamp`` keeps ``NaN``, so a no-hit reported
      as ``NaN`` would pass ``ClipTransform`` unchanged);
    * the observation spec is ``Bounded`` with exactly ``[low, high]``
      (``ClipTransform`` widens the bounds by the dtype resolution);
    * ``low`` and ``high`` are both required, finite, and default to the paper's range.

    It acts on observations only (``in_keys_inv`` is empty, so :meth:`inv` is the
    identity) and works on any batch shape: the rays are the last dimension but the
    clip is element-wise, so any shape is accepted.

    Keyword Args:
        low (float): lower bound of the sensor range in metres. Defaults to ``0.1``.
        high (float): upper bound of the sensor range in metres, also the value of a
            no-hit ray. Defaults to ``8.0``.
        in_keys (list of NestedKeys): entries to clip. Defaults to ``["rays"]``.
        out_keys (list of NestedKeys): where to write the result. Defaults to ``in_keys``.

    Raises:
        ValueError: (``sparsevis.schema.ConfigError``) if ``low`` or ``high`` is not a finite
            number, ``low >= high``, or ``in_keys`` and ``out_keys`` differ in length; (when the
            transform meets its parent env) for a spec of another dtype than floating point.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import RayClip
        >>> clip = RayClip(low=0.1, high=8.0)
        >>> td = TensorDict(rays=torch.tensor([0.05, 1.5, float("inf"), float("nan"), 9.0]))
        >>> clip(td)["rays"]
        tensor([0.1000, 1.5000, 8.0000, 8.0000, 8.0000])
    """

    def __init__(
        self,
        *,
        low: float = DEFAULT_LOW,
        high: float = DEFAULT_HIGH,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        keys, low, high = _in_out_keys(in_keys, out_keys), _scalar(low), _scalar(high)
        check_rules(ClipArgs, {"low": low, "high": high, **keys}, "RayClip")
        super().__init__(**keys, low=float(low), high=float(high))

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        return _clip_distances(obs, self.low, self.high)

    @_apply_to_composite
    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        check_rules(RayObservation, {"dtype": observation_spec.dtype}, "RayClip observation")
        return Bounded(
            low=self.low.to(observation_spec.dtype),
            high=self.high.to(observation_spec.dtype),
            shape=observation_spec.shape,
            dtype=observation_spec.dtype,
            device=observation_spec.device,
        )

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(low={self.low.item():g}, high={self.high.item():g}, "
            f"in_keys={self.in_keys}, out_keys={self.out_keys})"
        )
