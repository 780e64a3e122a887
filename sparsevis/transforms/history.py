"""RayHistory: the ray readings of earlier control steps as an observation of their own."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from tensordict.utils import NestedKey
from torchrl.data import Bounded, TensorSpec, Unbounded

from sparsevis.schema.rules import Rule, check_rules
from sparsevis.torchrl_compat import _apply_to_composite
from sparsevis.transforms._utils import _in_out_keys, _num_rays, arg
from sparsevis.transforms.episode_faults import EpisodeFaultArgs, State, _EpisodeFault, delay_line, pushed

__all__ = ["HISTORY_KEY", "RayHistory", "history_width"]

#: The observation key ``sensor_pipeline`` writes the history to.
HISTORY_KEY = "ray_history"


@dataclass(frozen=True)
class HistoryArgs(EpisodeFaultArgs):
    frames: int = arg(Rule(ge=1, integer=True))
    stride: int = arg(Rule(ge=1, integer=True))


def history_width(n_rays: int, frames: int) -> int:
    """Width of a history of ``frames`` readings of ``n_rays`` rays."""
    return n_rays * frames


class RayHistory(_EpisodeFault):
    """Writes to ``out_keys`` the readings of ``frames`` earlier control steps, ``stride`` steps
    apart (``t - stride``, ``t - 2 stride``, ... ``t - frames * stride``, newest first, each
    reading's rays contiguous), so that a memoryless policy knows the terrain its rays passed
    over (under the hind legs). At an episode's start the history holds that episode's first
    reading. The output's spec is the input's bounds repeated ``frames`` times.

    Args:
        frames (int): how many earlier readings (>= 1).
        stride (int): control steps between them (>= 1).

    Keyword Args:
        enabled (bool): off: the output is ``frames`` copies of the current reading.
        in_keys: the ray observation (default ``["rays"]``).
        out_keys: where the history goes (default ``["ray_history"]``); not the in_keys.

    Examples:
        >>> import torch
        >>> from sparsevis.transforms import RayHistory
        >>> hist = RayHistory(2, stride=2)
        >>> state = hist._new_state(torch.zeros(1))
        >>> outs = []
        >>> for t in range(1, 6):
        ...     out, state = hist._corrupt(torch.full((1,), float(t)), state)
        ...     outs.append(out.tolist())
        >>> outs
        [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 1.0]]
    """

    def __init__(
        self,
        frames: int,
        stride: int = 1,
        *,
        enabled: bool = True,
        in_keys: Sequence[NestedKey] | NestedKey | None = None,
        out_keys: Sequence[NestedKey] | NestedKey | None = None,
    ) -> None:
        keys = _in_out_keys(in_keys, [HISTORY_KEY] if out_keys is None else out_keys)
        check_rules(
            HistoryArgs, dict(frames=frames, stride=stride, enabled=enabled, generator=None, **keys), "RayHistory"
        )
        if set(map(str, keys["in_keys"])) & set(map(str, keys["out_keys"])):
            raise ValueError(f"RayHistory: out_keys={keys['out_keys']} must differ from in_keys={keys['in_keys']}")
        super().__init__(enabled, None, keys["in_keys"], keys["out_keys"])
        self.frames, self.stride = int(frames), int(stride)

    def _new_state(self, obs: torch.Tensor) -> State:
        return {"line": delay_line(obs, self.frames * self.stride)}

    def _corrupt(self, obs: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        line = state["line"].to(obs.dtype)
        length = self.frames * self.stride
        picks = torch.arange(length - self.stride, -1, -self.stride, device=obs.device)
        out = line.index_select(-1, picks).transpose(-1, -2).flatten(-2)
        return out, {"line": pushed(line, obs)}

    def _faulty(self, obs: torch.Tensor, state: State | None) -> tuple[torch.Tensor, State | None]:
        if self.enabled:
            return super()._faulty(obs, state)
        _num_rays("RayHistory", obs.shape, dtype=obs.dtype)
        return obs.repeat(*([1] * (obs.ndim - 1)), self.frames), state

    @_apply_to_composite
    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        n = _num_rays("RayHistory", observation_spec.shape, dtype=observation_spec.dtype)
        shape = (*observation_spec.shape[:-1], history_width(n, self.frames))
        kwargs = dict(shape=shape, dtype=observation_spec.dtype, device=observation_spec.device)
        if isinstance(observation_spec, Bounded):
            low, high = observation_spec.space.low, observation_spec.space.high
            return Bounded(low=torch.cat([low] * self.frames, -1), high=torch.cat([high] * self.frames, -1), **kwargs)
        return Unbounded(**kwargs)
