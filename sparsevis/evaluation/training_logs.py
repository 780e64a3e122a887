"""Training logs of runs as arrays: read, chain, summarise (no plotting; ``plots.py`` draws them).

``read_training_log(run_dir)`` accepts either

1. a *wide CSV* anywhere under the run directory (``<run>/**/*.csv``) whose header has a
   ``frames`` column and at least one of ``episode_return``, ``policy_loss``,
   ``policy_noise``, optionally ``stage`` (a stage name per row); one row per logged
   iteration::

       frames,stage,episode_return,policy_loss,policy_noise
       100000,warmup,-12.3,0.041,0.98

2. or TorchRL's ``CSVLogger`` layout, ``<run>/**/scalars/<name>.csv`` with header-less
   ``step,value`` rows for ``name`` in ``episode_return``, ``policy_loss``, ``policy_noise``
   (the step taken as frames) and optionally ``stage`` (a numeric stage index).
"""

from __future__ import annotations

import csv
import glob
import math
import os
from typing import Mapping, Sequence

import numpy as np

__all__ = [
    "TRAINING_COLUMNS",
    "read_training_log",
    "chain_training_logs",
    "stage_summary",
    "noise_trend",
    "truncate_log",
]

TRAINING_COLUMNS = ("frames", "stage", "episode_return", "policy_loss", "policy_noise")
METRICS = ("episode_return", "policy_loss", "policy_noise")


def _float(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def read_training_log(run_dir: str) -> dict[str, np.ndarray]:
    """``{"frames", "stage", "episode_return", "policy_loss", "policy_noise"}`` arrays of a run
    (see the module docstring for the accepted layouts); ``FileNotFoundError`` if none."""
    for path in sorted(glob.glob(os.path.join(run_dir, "**", "*.csv"), recursive=True)):
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            header = reader.fieldnames or []
            if "frames" not in header or not any(m in header for m in METRICS):
                continue
            rows = list(reader)
        out = {"frames": np.array([_float(r["frames"]) for r in rows])}
        out["stage"] = np.array([r.get("stage", "") or "" for r in rows], dtype=object)
        for m in (*METRICS, "wall_time_s"):
            out[m] = np.array([_float(r.get(m)) for r in rows])
        return out
    scalars = glob.glob(os.path.join(run_dir, "**", "scalars", "*.csv"), recursive=True)
    by_name = {os.path.splitext(os.path.basename(p))[0]: p for p in scalars}
    if any(m in by_name for m in METRICS):
        series = {}
        for name in (*METRICS, "stage"):
            if name in by_name:
                data = np.loadtxt(by_name[name], delimiter=",", ndmin=2)
                series[name] = (data[:, 0], data[:, 1])
        frames = np.unique(np.concatenate([s[0] for s in series.values()]))
        out = {"frames": frames}
        for name in METRICS:
            out[name] = (
                np.interp(frames, *series[name], left=np.nan, right=np.nan)
                if name in series
                else np.full(frames.shape, np.nan)
            )
        if "stage" in series:
            idx = np.searchsorted(series["stage"][0], frames, side="right") - 1
            vals = series["stage"][1][np.clip(idx, 0, None)]
            out["stage"] = np.array([str(int(v)) if i >= 0 else "" for i, v in zip(idx, vals)], dtype=object)
        else:
            out["stage"] = np.array([""] * len(frames), dtype=object)
        out["wall_time_s"] = np.full(frames.shape, np.nan)
        return out
    raise FileNotFoundError(
        f"no training log under {run_dir!r}: expected a CSV with columns {list(TRAINING_COLUMNS)} "
        "or TorchRL CSVLogger files scalars/{episode_return,policy_loss,policy_noise}.csv"
    )


def chain_training_logs(logs: Sequence[Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """One curriculum trained in consecutive runs (a warm-up run, then a run started from its
    policy with ``init_from``) as one log: each run's frames and wall time continue from the
    previous run's last values."""
    if not logs:
        raise ValueError("chain_training_logs needs at least one log")
    parts: dict[str, list[np.ndarray]] = {k: [] for k in logs[0]}
    frames0 = wall0 = 0.0
    for log in logs:
        for key in parts:
            value = np.asarray(log[key])
            if key == "frames":
                value = value + frames0
            elif key == "wall_time_s":
                value = value + wall0
            parts[key].append(value)
        if len(log["frames"]):
            frames0 = float(parts["frames"][-1][-1])
            wall = np.asarray(log["wall_time_s"], dtype=float)
            wall0 += float(np.nanmax(wall)) if np.isfinite(wall).any() else 0.0
    return {k: np.concatenate(v) for k, v in parts.items()}


def stage_summary(log: Mapping[str, np.ndarray]) -> list[dict]:
    """Per stage, in training order: frames, wall-clock hours (from ``wall_time_s``; NaN
    without it) and the policy noise at the stage's last logged iteration."""
    stages, frames = log["stage"], np.asarray(log["frames"], dtype=float)
    wall = np.asarray(log.get("wall_time_s", np.full(frames.shape, np.nan)), dtype=float)
    rows: list[dict] = []
    start = 0
    for k in range(1, len(stages) + 1):
        if k < len(stages) and stages[k] == stages[start]:
            continue
        f0 = frames[start - 1] if start else 0.0
        w0 = wall[start - 1] if start else 0.0
        rows.append(
            {
                "stage": str(stages[start]),
                "frames": int(frames[k - 1] - f0),
                "hours": float(wall[k - 1] - w0) / 3600.0,
                "final_noise": float(log["policy_noise"][k - 1]),
            }
        )
        start = k
    return rows


def noise_trend(log: Mapping[str, np.ndarray]) -> dict:
    """How a run's policy noise moved: its first and last logged values and the least-squares
    slope in noise per million frames (the stage-ending signal of the paper is the noise
    reaching 0.2, so a positive slope means the stage can only end on its budget).  Rows
    without a noise value are skipped; fewer than two rows give a NaN slope."""
    frames = np.asarray(log["frames"], dtype=float)
    noise = np.asarray(log["policy_noise"], dtype=float)
    ok = np.isfinite(frames) & np.isfinite(noise)
    frames, noise = frames[ok], noise[ok]
    if len(frames) < 2 or np.ptp(frames) == 0:
        slope = math.nan
    else:
        slope = float(np.polyfit(frames / 1e6, noise, 1)[0])
    first = float(noise[0]) if len(noise) else math.nan
    last = float(noise[-1]) if len(noise) else math.nan
    return {
        "frames": float(frames[-1] - frames[0]) if len(frames) else 0.0,
        "first": first,
        "last": last,
        "slope_per_million": slope,
    }


def truncate_log(log: Mapping[str, np.ndarray], max_frames: float) -> dict[str, np.ndarray]:
    """The rows of a log up to ``max_frames`` frames (to compare runs over the same budget)."""
    keep = np.asarray(log["frames"], dtype=float) <= max_frames
    return {k: np.asarray(v)[keep] for k, v in log.items()}
