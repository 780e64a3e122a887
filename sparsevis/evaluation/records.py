"""Per-episode records and per-scenario summaries from recorded episodes, and their files.

Episode record (one row of ``episodes.csv`` / an object of ``episodes.json``)::

    scenario, episode, seed, terrain, success, fell, diverged, end_reason,
    fall_cause    for a fall, the fall tests its last state failed (``tilt``, ``height``,
                  ``contact:<body>``, space-separated); empty otherwise
    time_s        duration of the episode (s)
    distance_m    planar straight-line distance of the base from its start (m)
    progress_x_m  base x displacement (m)
    goal_x, start_x            goal line and first obstacle edge (m)
    t_reach_s     time the fore feet reach the first obstacle (see ``reach_time``), nan on flat
    n_counted     counted steps (``metrics`` module docstring)
    {vx,vy,yaw}_{mse,mean,std}   per-episode error statistics (m/s, m/s, deg)
    yaw_rate_{mean,std}          base yaw rate (deg/s; the turning test)
    param_<name>  the terrain parameters drawn for the episode (e.g. param_riser)

Scenario summary (one row of ``summary.csv``): the scenario's settings, ``episodes``,
``success_rate``, ``fall_rate``, ``fall_causes`` (each cause with the number of falls it
was part of, e.g. ``contact:LH_HIP 48, tilt 12``), ``diverged``, the pooled ``{vx,vy,yaw}_{n,mse,mean,std}``,
``yaw_rate_{mean,std}``, ``time_mean_s``, ``t_reach_mean_s``, and for Table IV rows the
``ratio_{vx,vy,yaw}_{mse,mean,std}`` to the reference scenario.
"""

from __future__ import annotations

import csv
import json
import math
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from sparsevis.evaluation import metrics
from sparsevis.evaluation.metrics import ERROR_TERMS, ErrorStats

__all__ = [
    "FOOT_RADIUS",
    "count_fall_causes",
    "episode_errors",
    "reach_time",
    "episode_records",
    "scenario_summary",
    "add_ratios",
    "write_csv",
    "write_json",
    "read_json",
]

FOOT_RADIUS = 0.031  # m, ANYmal B foot sphere
YAW_RATE_INDEX = 24  # proprio: base angular velocity z (body frame)


def episode_errors(proprio: np.ndarray) -> dict[str, np.ndarray]:
    """The error terms ``[E, T]`` from ``proprio`` ``[E, T, 37]``; yaw in degrees."""
    out = {term: proprio[..., i].astype(np.float64) for term, i in ERROR_TERMS.items()}
    out["yaw"] = np.degrees(out["yaw"])
    return out


def reach_time(fore_foot_x: np.ndarray, start_x: float, control_dt: float, length: int) -> float:
    """Time (s) the foremost fore-foot centre first comes within one foot radius of the first
    obstacle edge ``start_x`` (Fig. 7's dotted line); ``nan`` if it never does."""
    return metrics.first_crossing_time(fore_foot_x, start_x - FOOT_RADIUS, control_dt, length)


def _finite(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def episode_records(scenario, eps, *, skip_s: float = metrics.DEFAULT_SKIP_S):
    """(records, per-episode ErrorStats per term, yaw-rate stats) of one scenario's episodes."""
    E, T = eps.n_episodes, eps.n_steps
    # A diverged episode's last observation is zeroed by the env: it does not count.
    mask = metrics.counted_steps(eps.lengths - eps.diverged.astype(np.int64), T, eps.control_dt, skip_s)
    errors = episode_errors(eps.proprio)
    per_term = {term: metrics.masked_error_stats(np.nan_to_num(e), mask) for term, e in errors.items()}
    yaw_rate = np.degrees(np.nan_to_num(eps.proprio[..., YAW_RATE_INDEX].astype(np.float64)))
    yaw_rate_stats = metrics.masked_error_stats(yaw_rate, mask)
    records = []
    for i in range(E):
        L = int(eps.lengths[i])
        xy = eps.base_pos[i, :L, :2] if L else np.zeros((0, 2))
        obstacle = eps.terrain_kind[i] != "flat"
        rec: dict[str, Any] = {
            "scenario": scenario.name,
            "episode": i,
            "seed": int(eps.seeds[i]),
            "terrain": eps.terrain_kind[i],
            "success": bool(eps.success[i]),
            "fell": bool(eps.fell[i]),
            "diverged": bool(eps.diverged[i]),
            "end_reason": eps.end_reason[i],
            "fall_cause": eps.fall_cause[i] if eps.fall_cause else "",
            "time_s": L * eps.control_dt,
            "distance_m": metrics.planar_distance(xy, eps.start_pos[i, :2]) if L else 0.0,
            "progress_x_m": float(xy[-1, 0] - eps.start_pos[i, 0]) if L else 0.0,
            "goal_x": float(eps.goal_x[i]),
            "start_x": float(eps.start_x[i]),
            "t_reach_s": (reach_time(eps.fore_foot_x[i], eps.start_x[i], eps.control_dt, L) if obstacle else math.nan),
            "n_counted": int(mask[i].sum()),
        }
        for term, stats in per_term.items():
            s = stats[i]
            rec.update({f"{term}_mse": s.mse, f"{term}_mean": s.mean, f"{term}_std": s.std})
        rec["yaw_rate_mean"] = yaw_rate_stats[i].mean
        rec["yaw_rate_std"] = yaw_rate_stats[i].std
        for k, v in sorted(eps.terrain_params[i].items()):
            rec[f"param_{k}"] = v
        records.append(rec)
    return records, per_term, yaw_rate_stats


def count_fall_causes(records: Iterable[Mapping]) -> str:
    """``"contact:LH_HIP 48, tilt 12"``: each fall cause with the number of falls it was part
    of, most frequent first (one fall may have several causes); ``""`` without falls."""
    counts: dict[str, int] = {}
    for r in records:
        for cause in str(r.get("fall_cause") or "").split():
            counts[cause] = counts.get(cause, 0) + 1
    return ", ".join(f"{c} {k}" for c, k in sorted(counts.items(), key=lambda ck: (-ck[1], ck[0])))


def scenario_summary(
    scenario,
    records: Sequence[Mapping],
    per_term: Mapping[str, Sequence[ErrorStats]],
    yaw_rate_stats: Sequence[ErrorStats],
) -> dict[str, Any]:
    """One summary row (see module docstring)."""
    row: dict[str, Any] = {
        "scenario": scenario.name,
        "label": scenario.label,
        "terrain": scenario.terrain,
        "vx": scenario.vx,
        "vy": scenario.vy,
        "yaw_lead": scenario.yaw_lead,
        "goal": scenario.goal,
        "noise_std": scenario.noise_std,
        "ablate": " ".join(str(r) for r in scenario.ablate),
        "episode_length_s": scenario.episode_length_s,
        "episodes": len(records),
        "success_rate": metrics.success_rate([r["success"] for r in records]),
        "fall_rate": metrics.success_rate([r["fell"] for r in records]),
        "fall_causes": count_fall_causes(records),
        "diverged": int(sum(r["diverged"] for r in records)),
        "time_mean_s": float(np.mean([r["time_s"] for r in records])) if records else math.nan,
    }
    reach = [r["t_reach_s"] for r in records if math.isfinite(r["t_reach_s"])]
    row["t_reach_mean_s"] = float(np.mean(reach)) if reach else math.nan
    for term, stats in per_term.items():
        row.update(metrics.pool(stats).as_dict(f"{term}_"))
    yr = metrics.pool(yaw_rate_stats)
    row["yaw_rate_mean"], row["yaw_rate_std"] = yr.mean, yr.std
    if scenario.base is not None:
        row["base"] = scenario.base
    return row


def stats_of(row: Mapping, term: str) -> ErrorStats:
    return ErrorStats(
        int(row[f"{term}_n"]), float(row[f"{term}_mse"]), float(row[f"{term}_mean"]), float(row[f"{term}_std"])
    )


def add_ratios(row: dict, reference: Mapping) -> dict:
    """Add ``ratio_<term>_<stat>`` (Table IV) of ``row`` to ``reference``; returns ``row``."""
    for term in ERROR_TERMS:
        for stat, value in metrics.ratio_row(stats_of(row, term), stats_of(reference, term)).items():
            row[f"ratio_{term}_{stat}"] = value
    row["reference"] = reference["scenario"]
    return row


# ------------------------------------------------------------------------------- files


def _jsonable(v: Any) -> Any:
    if isinstance(v, (np.floating, float)):
        return _finite(float(v))
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, Mapping):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


def write_json(path: str, obj: Any) -> None:
    """JSON with ``nan``/``inf`` written as ``null`` (valid JSON)."""
    with open(path, "w") as f:
        json.dump(_jsonable(obj), f, indent=2)
        f.write("\n")


def read_json(path: str) -> Any:
    with open(path) as f:
        return json.load(f)


def write_csv(path: str, rows: Iterable[Mapping]) -> None:
    """CSV with the union of the rows' keys as columns, in first-seen order."""
    rows = list(rows)
    columns: list[str] = []
    for r in rows:
        columns += [k for k in r if k not in columns]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, restval="")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in r.items()})
