"""Evaluation metrics as pure functions on numpy arrays (no simulator, no torch).

Definitions (fixed; Tables III-V of the paper are computed with exactly these):

Success rate
    The fraction of episodes whose ``success`` flag is true at the episode's end. The env
    defines success (``sparsevis.envs.task``): no fall and, on obstacle terrains, the base
    has passed the goal line; on flat ground, not falling. A diverged simulation is a failure.

Error terms
    The three control errors the policy is fed, read from ``proprio`` at every control step:
    ``v̄x = vx_ref - vx`` and ``v̄y = vy_ref - vy`` (m/s, heading frame, indices 5-6) and
    ``ψ̄ = ψ_ref - ψ`` (index 4, reported in **degrees**).

Counted time steps
    Control step ``k`` (0-based) is the observation after the ``k``-th action, at time
    ``t_k = (k + 1) * control_dt`` from the episode start. A step counts if
    ``t_k > skip_s`` (``skip_s = 1.0`` s by default: the robot is dropped from
    ``spawn_height`` and settles first) and ``k`` lies within the episode, i.e. up to and
    including the step that ended it: a fall, the time limit, or -- in the harness's default
    ``stop_at_goal`` mode -- the first step at which an obstacle course counts as passed.
    Failed episodes count with the steps they lived; an episode shorter than ``skip_s``
    contributes no steps.

Pooling ("MSE, mean ± std", Table III)
    For each error term, all counted steps of all episodes of a scenario are pooled into
    one sample, and its mean squared error ``MSE = mean(e**2)``, mean and population
    standard deviation (``ddof = 0``) are reported, so that ``MSE = mean**2 + std**2``
    holds exactly (the paper's rows satisfy it up to rounding). Pooling weights episodes by
    their number of counted steps. Per-episode statistics use the same formulas on one
    episode's counted steps; ``pool`` recombines them exactly.

Ratios (Table IV)
    Each of MSE, mean and std of a row divided by the same statistic of a reference row
    (the noiseless stairs row, v_x = 0.6): ``ratio = value / reference``, signed, ``nan``
    where the reference statistic is 0.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np

__all__ = [
    "ErrorStats",
    "ERROR_TERMS",
    "DEFAULT_SKIP_S",
    "success_rate",
    "error_stats",
    "pool",
    "masked_error_stats",
    "counted_steps",
    "ratio",
    "ratio_row",
    "first_crossing_time",
    "planar_distance",
    "summarise_stats",
]

#: Error terms and the proprio index they are read from; ``yaw`` is converted to degrees.
ERROR_TERMS: dict[str, int] = {"vx": 5, "vy": 6, "yaw": 4}
DEFAULT_SKIP_S = 1.0


@dataclass(frozen=True)
class ErrorStats:
    """Statistics of one error sample: ``n`` values, their MSE, mean and std (ddof=0)."""

    n: int
    mse: float
    mean: float
    std: float

    def as_dict(self, prefix: str = "") -> dict[str, float]:
        return {f"{prefix}{k}": v for k, v in asdict(self).items()}

    @classmethod
    def empty(cls) -> "ErrorStats":
        return cls(0, math.nan, math.nan, math.nan)


def success_rate(success: Sequence[bool] | np.ndarray) -> float:
    """Fraction of true values (``nan`` for no episodes)."""
    s = np.asarray(success, dtype=bool).reshape(-1)
    return float(s.mean()) if s.size else math.nan


def error_stats(errors: Sequence[float] | np.ndarray) -> ErrorStats:
    """MSE, mean and population std of a 1-D sample (non-finite values are an error)."""
    e = np.asarray(errors, dtype=np.float64).reshape(-1)
    if e.size == 0:
        return ErrorStats.empty()
    if not np.isfinite(e).all():
        raise ValueError("error_stats: the sample holds non-finite values")
    return ErrorStats(int(e.size), float(np.mean(e * e)), float(e.mean()), float(e.std()))


def pool(stats: Iterable[ErrorStats]) -> ErrorStats:
    """Exact statistics of the union of the samples behind ``stats`` (weights ``n``)."""
    stats = [s for s in stats if s.n > 0]
    if not stats:
        return ErrorStats.empty()
    n = np.array([s.n for s in stats], dtype=np.float64)
    total = float(n.sum())
    means = np.array([s.mean for s in stats])
    stds = np.array([s.std for s in stats])
    mean = float(np.dot(n, means) / total)
    mse = float(np.dot(n, [s.mse for s in stats]) / total)
    # within- plus between-sample variance: exact, and stable where mse ~ mean**2
    var = float(np.dot(n, stds**2 + (means - mean) ** 2) / total)
    return ErrorStats(int(total), mse, mean, math.sqrt(max(var, 0.0)))


def counted_steps(
    lengths: Sequence[int] | np.ndarray, n_steps: int, control_dt: float, skip_s: float = DEFAULT_SKIP_S
) -> np.ndarray:
    """Boolean mask ``[episodes, n_steps]`` of the counted steps (see module docstring).

    ``lengths[i]``: number of control steps episode ``i`` lived (its last step included).
    """
    lengths = np.asarray(lengths, dtype=np.int64).reshape(-1, 1)
    k = np.arange(n_steps)[None, :]
    t = (k + 1) * float(control_dt)
    return (k < lengths) & (t > float(skip_s) + 1e-9)


def masked_error_stats(errors: np.ndarray, mask: np.ndarray) -> list[ErrorStats]:
    """Per-row statistics of ``errors[i][mask[i]]`` for a ``[episodes, steps]`` array."""
    errors = np.asarray(errors, dtype=np.float64)
    mask = np.asarray(mask, dtype=bool)
    if errors.shape != mask.shape:
        raise ValueError(f"masked_error_stats: errors {errors.shape} and mask {mask.shape} differ")
    return [error_stats(e[m]) for e, m in zip(errors, mask)]


def ratio(value: float, reference: float) -> float:
    """``value / reference``; ``nan`` where the reference is 0 or either is ``nan``."""
    if reference == 0 or not (math.isfinite(value) and math.isfinite(reference)):
        return math.nan
    return float(value) / float(reference)


def ratio_row(stats: ErrorStats, reference: ErrorStats) -> dict[str, float]:
    """Ratios of MSE, mean and std of ``stats`` to those of ``reference`` (Table IV)."""
    return {k: ratio(getattr(stats, k), getattr(reference, k)) for k in ("mse", "mean", "std")}


def first_crossing_time(x: np.ndarray, threshold: float, control_dt: float, length: int | None = None) -> float:
    """Time ``(k + 1) * control_dt`` of the first step ``k`` with ``x[k] >= threshold``.

    Only the first ``length`` steps are searched; ``nan`` if ``x`` never reaches it.
    """
    x = np.asarray(x, dtype=np.float64).reshape(-1)
    if length is not None:
        x = x[:length]
    hit = np.flatnonzero(x >= threshold)
    return float((hit[0] + 1) * control_dt) if hit.size else math.nan


def planar_distance(xy: np.ndarray, start: Sequence[float] | None = None) -> float:
    """Straight-line planar distance (m) between ``start`` (or ``xy[0]``) and ``xy[-1]``."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if xy.shape[0] == 0:
        return math.nan
    s = xy[0] if start is None else np.asarray(start, dtype=np.float64)
    return float(np.hypot(*(xy[-1] - s)))


def summarise_stats(per_episode: Mapping[str, Sequence[ErrorStats]]) -> dict[str, ErrorStats]:
    """Pool the per-episode statistics of every error term."""
    return {term: pool(stats) for term, stats in per_episode.items()}
