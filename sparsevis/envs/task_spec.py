"""What one episode asks of the robot: a terrain kind and a reference command.

The environment draws a ``TaskDraw`` at every episode start of every sub-environment from a
*task sampler*: any picklable object with ``sample(rng: np.random.Generator) -> TaskDraw``.
The curriculum (``sparsevis.curriculum``) provides samplers for its stages; this module
holds the environment's own default, a fixed terrain with uniform command ranges, and the
parsers of a command's numbers (``real``, ``interval``) that the curriculum's ranges share.
Terrain *parameters* (step heights, slopes, ...) are drawn by the environment from its
terrain config, not by the sampler.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Protocol, Sequence

import numpy as np

from sparsevis.schema.env import TaskConfig
from sparsevis.schema.rules import check_rules

__all__ = ["TaskDraw", "TaskSampler", "FixedTerrainSampler", "real", "interval"]


def real(value: Any, what: str) -> float:
    """``value`` as a finite float, or ValueError naming ``what`` and the value."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{what} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{what} must be finite, got {value!r}")
    return value


def interval(value: Any, what: str) -> tuple[float, float]:
    """``value`` as a ``(lo, hi)`` float pair with ``lo <= hi``, or ValueError naming ``what``
    and the value (a curriculum's command ranges; ``env.task``'s are its schema's span rule)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise ValueError(f"{what} must be a pair [lo, hi] of numbers, got {value!r}")
    pair = tuple(value)
    if len(pair) != 2:
        raise ValueError(f"{what} must be a pair [lo, hi] of numbers, got {value!r}")
    lo, hi = (real(v, what) for v in pair)
    if lo > hi:
        raise ValueError(f"{what} must satisfy lo <= hi, got lo={lo!r} > hi={hi!r}")
    return lo, hi


@dataclass(frozen=True)
class TaskDraw:
    """One episode's task.

    Attributes:
        terrain: a terrain kind of ``sparsevis.envs.terrain.TERRAIN_KINDS``.
        vx: forward reference velocity in the heading frame, m/s.
        vy: lateral reference velocity in the heading frame (+ = left), m/s.
        yaw_ref: reference yaw relative to the initial yaw, rad.
        yaw_lead: if set, the reference yaw is kept this far (rad) ahead of the measured yaw
            at every step (the paper's turning test, Fig. 6(d)); ``yaw_ref`` is then ignored.
    """

    terrain: str
    vx: float
    vy: float
    yaw_ref: float = 0.0
    yaw_lead: float | None = None


class TaskSampler(Protocol):
    """The environment's sampler protocol; implemented by :class:`FixedTerrainSampler` here
    and by the curriculum's ``StageSampler`` (one per stage)."""

    def sample(self, rng: np.random.Generator) -> TaskDraw: ...


@dataclass(frozen=True)
class FixedTerrainSampler:
    """A fixed terrain kind with commands uniform in ``vx`` x ``vy`` (m/s).

    ``zero_below``: a sampled ``|vx|`` below it becomes 0 (the warm-up's standing commands).
    Equal bounds give a fixed command.
    """

    terrain: str = "flat"
    vx: Sequence[float] = (0.0, 0.7)
    vy: Sequence[float] = (0.0, 0.0)
    zero_below: float = 0.0
    yaw_ref: float = 0.0
    yaw_lead: float | None = None

    def __post_init__(self):
        # The ranges of env.task (TaskConfig's rules), whichever way the sampler is made.
        command = {"vx": list(self.vx), "vy": list(self.vy), "zero_below": self.zero_below}
        check_rules(TaskConfig, command, "task")

    def sample(self, rng: np.random.Generator) -> TaskDraw:
        vx = float(rng.uniform(*self.vx)) if self.vx[0] < self.vx[1] else float(self.vx[0])
        vy = float(rng.uniform(*self.vy)) if self.vy[0] < self.vy[1] else float(self.vy[0])
        if abs(vx) < self.zero_below:
            vx = 0.0
        return TaskDraw(self.terrain, vx, vy, self.yaw_ref, self.yaw_lead)
