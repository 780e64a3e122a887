"""Figures of the paper as PNG (matplotlib, Agg backend, exact pixel sizes).

* ``plot_velocities`` (Fig. 7): body velocities v_x, v_y (base frame, m/s) and base height
  (world z, m) over time, mean ± std band across repetitions, one colour per scenario, with a
  dotted vertical line at the mean time the fore feet reach the first step.
* ``plot_joints`` (Fig. 8): one episode's body velocities and fore-leg hip (HFE) and knee
  (KFE) flexion angles (rad) over time, the reach time dotted.
* ``plot_success_bars``: a study's success rates.
* ``plot_training`` (Fig. 5): episode return, policy loss and policy noise against frames
  for one or more run directories (seeds), stage changes marked.

Training logs are read by ``training_logs.py`` (its names are re-exported here).

Every figure is ``width`` x ``height`` pixels at ``dpi`` (defaults 1200 x 900 at 150 dpi).
"""

from __future__ import annotations

import math
import os
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sparsevis.evaluation.training_logs import (  # noqa: E402, F401 - re-exported
    METRICS as _METRICS,
    TRAINING_COLUMNS,
    chain_training_logs,
    noise_trend,
    read_training_log,
    stage_summary,
    truncate_log,
)

__all__ = [
    "TRAINING_COLUMNS",
    "save_figure",
    "mean_std_band",
    "plot_velocities",
    "plot_joints",
    "plot_success_bars",
    "read_training_log",
    "plot_training",
    "velocity_series",
    "chain_training_logs",
    "stage_summary",
    "noise_trend",
    "truncate_log",
]

_METRIC_LABELS = {"episode_return": "episode return", "policy_loss": "policy loss", "policy_noise": "policy noise"}
# proprio indices (sparsevis.envs.task): base height, body-frame linear velocity, joints.
_HEIGHT, _VX, _VY = 0, 19, 20
_FORE_JOINTS = {"LF_HFE": 8, "RF_HFE": 11, "LF_KFE": 9, "RF_KFE": 12}


def _figure(width: int, height: int, dpi: int, nrows: int):
    return plt.subplots(nrows, 1, figsize=(width / dpi, height / dpi), dpi=dpi, squeeze=False, sharex=True)


def save_figure(fig, path: str, dpi: int) -> str:
    """Save with the figure's exact pixel size (no tight bounding box) and close it."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def mean_std_band(values: np.ndarray, min_count: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-column mean, std (ddof 0) and count of ``[E, T]`` values, ignoring ``nan``
    (episodes that have ended); ``nan`` where fewer than ``min_count`` episodes remain."""
    v = np.asarray(values, dtype=np.float64)
    count = np.isfinite(v).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        total = np.nansum(v, axis=0)
        mean = total / count
        var = np.nansum((v - mean) ** 2, axis=0) / count
    keep = count >= min_count
    return np.where(keep, mean, np.nan), np.where(keep, np.sqrt(var), np.nan), count


def velocity_series(label: str, eps, t_reach: float | None = None) -> dict:
    """The arrays ``plot_velocities`` draws, from an ``EpisodeBatch``."""
    T = eps.n_steps
    return {
        "label": label,
        "t": (np.arange(T) + 1) * eps.control_dt,
        "vx": eps.proprio[..., _VX],
        "vy": eps.proprio[..., _VY],
        "height": eps.proprio[..., _HEIGHT],
        "t_reach": t_reach,
    }


def plot_velocities(
    series: Sequence[Mapping],
    path: str,
    *,
    width: int = 1200,
    height: int = 900,
    dpi: int = 150,
    title: str | None = None,
) -> str:
    """Fig. 7: v_x, v_y and base height, mean ± std across repetitions per scenario."""
    fig, axes = _figure(width, height, dpi, 3)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    names = (("vx", "$v_x$ [m/s]"), ("vy", "$v_y$ [m/s]"), ("height", "height [m]"))
    for j, s in enumerate(series):
        c = colors[j % len(colors)]
        for ax, (key, ylabel) in zip(axes[:, 0], names):
            mean, std, _ = mean_std_band(s[key])
            ax.plot(s["t"], mean, color=c, lw=1.2, label=s["label"])
            ax.fill_between(s["t"], mean - std, mean + std, color=c, alpha=0.25, lw=0)
            tr = s.get("t_reach")
            if tr is not None and math.isfinite(tr):
                ax.axvline(tr, color=c, ls=":", lw=1.2)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    return save_figure(fig, path, dpi)


def plot_joints(
    eps,
    episode: int,
    path: str,
    *,
    t_reach: float | None = None,
    label: str = "",
    width: int = 1200,
    height: int = 900,
    dpi: int = 150,
) -> str:
    """Fig. 8: one episode's body velocities and fore-leg HFE/KFE angles over time."""
    L = int(eps.lengths[episode])
    t = (np.arange(L) + 1) * eps.control_dt
    p = eps.proprio[episode, :L]
    fig, axes = _figure(width, height, dpi, 3)
    axes[0, 0].plot(t, p[:, _VX], label="$v_x$")
    axes[0, 0].plot(t, p[:, _VY], label="$v_y$")
    axes[0, 0].set_ylabel("body velocity [m/s]")
    for name in ("LF_HFE", "RF_HFE"):
        axes[1, 0].plot(t, p[:, _FORE_JOINTS[name]], label=name)
    axes[1, 0].set_ylabel("hip flexion [rad]")
    for name in ("LF_KFE", "RF_KFE"):
        axes[2, 0].plot(t, p[:, _FORE_JOINTS[name]], label=name)
    axes[2, 0].set_ylabel("knee flexion [rad]")
    for ax in axes[:, 0]:
        if t_reach is not None and math.isfinite(t_reach):
            ax.axvline(t_reach, color="k", ls=":", lw=1.2)
        ax.legend(loc="best", fontsize="small")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title(f"{label} (episode {episode})".strip())
    fig.tight_layout()
    return save_figure(fig, path, dpi)


def plot_success_bars(
    labels: Sequence[str],
    rates: Sequence[float],
    path: str,
    *,
    title: str | None = None,
    width: int = 1200,
    height: int = 900,
    dpi: int = 150,
) -> str:
    """Horizontal bars of success rates (percent), one per scenario, in table order."""
    fig, axes = plt.subplots(figsize=(width / dpi, height / dpi), dpi=dpi)
    y = np.arange(len(labels))
    vals = [100 * r if r is not None and math.isfinite(r) else 0.0 for r in rates]
    axes.barh(y, vals, color="tab:blue")
    axes.set_yticks(y, labels, fontsize="x-small")
    axes.invert_yaxis()
    axes.set_xlim(0, 105)
    axes.set_xlabel("success rate [%]")
    for yi, v in zip(y, vals):
        axes.text(v + 1, yi, f"{v:.1f}", va="center", fontsize="x-small")
    if title:
        axes.set_title(title, fontsize="small")
    fig.tight_layout()
    return save_figure(fig, path, dpi)


# ---------------------------------------------------------------------- training curves


def plot_training(
    run_dirs: Sequence[str],
    path: str,
    *,
    labels: Sequence[str] | None = None,
    width: int = 1200,
    height: int = 900,
    dpi: int = 150,
    chain: bool = False,
    max_frames: float | None = None,
) -> str:
    """Fig. 5: episode return, policy loss and policy noise vs frames, one line per run;
    stage changes (where the ``stage`` column changes) as dashed vertical lines.  With
    ``chain`` the runs are consecutive parts of one curriculum, drawn as one line; with
    ``max_frames`` only the rows up to that many frames (of each run, or of the chain)."""
    fig, axes = _figure(width, height, dpi, 3)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    logs = [read_training_log(run) for run in run_dirs]
    if chain:
        logs = [chain_training_logs(logs)]
        labels = labels or [" + ".join(os.path.basename(os.path.normpath(r)) for r in run_dirs)]
    if max_frames is not None:
        logs = [truncate_log(log, max_frames) for log in logs]
    for j, log in enumerate(logs):
        run = run_dirs[j]
        c = colors[j % len(colors)]
        name = labels[j] if labels else os.path.basename(os.path.normpath(run))
        for ax, m in zip(axes[:, 0], _METRICS):
            ax.plot(log["frames"], log[m], color=c, lw=1.0, label=name)
        stages = log["stage"]
        for k in range(1, len(stages)):
            if stages[k] != stages[k - 1] and stages[k]:
                for ax in axes[:, 0]:
                    ax.axvline(log["frames"][k], color=c, ls="--", lw=0.6, alpha=0.6)
                axes[0, 0].annotate(
                    str(stages[k]),
                    (log["frames"][k], 1.0),
                    xycoords=("data", "axes fraction"),
                    fontsize="x-small",
                    color=c,
                    va="top",
                )
    for ax, m in zip(axes[:, 0], _METRICS):
        ax.set_ylabel(_METRIC_LABELS[m])
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("frames")
    fig.tight_layout()
    return save_figure(fig, path, dpi)


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m sparsevis.evaluation.plots RUN_DIR [RUN_DIR ...] --out fig5.png [--chain]``."""
    import argparse

    parser = argparse.ArgumentParser(description="Plot training curves (Fig. 5) of run directories.")
    parser.add_argument("runs", nargs="+", help="run directories (one per seed)")
    parser.add_argument("--out", default="training_curves.png")
    parser.add_argument("--width", type=int, default=1200)
    parser.add_argument("--height", type=int, default=900)
    parser.add_argument(
        "--chain", action="store_true", help="the runs are consecutive parts of one curriculum (one line)"
    )
    parser.add_argument(
        "--max-frames",
        type=float,
        default=None,
        help="only the rows up to this many frames (compare runs over one budget)",
    )
    parser.add_argument(
        "--labels", nargs="+", default=None, help="one legend label per run (default: the run directories' names)"
    )
    args = parser.parse_args(argv)
    if args.labels is not None and len(args.labels) != (1 if args.chain else len(args.runs)):
        parser.error(
            f"--labels needs {1 if args.chain else len(args.runs)} label(s), got {len(args.labels)}: {args.labels}"
        )
    print(
        plot_training(
            args.runs,
            args.out,
            width=args.width,
            height=args.height,
            chain=args.chain,
            labels=args.labels,
            max_frames=args.max_frames,
        )
    )
    if not args.chain:
        print("| run | frames | policy noise first -> last | slope [per 1M frames] |\n|---|---:|---:|---:|")
        for j, run in enumerate(args.runs):
            log = read_training_log(run)
            t = noise_trend(log if args.max_frames is None else truncate_log(log, args.max_frames))
            name = args.labels[j] if args.labels else run
            print(
                f"| {name} | {t['frames']:,.0f} | {t['first']:.3f} -> {t['last']:.3f} | {t['slope_per_million']:+.3f} |"
            )
    if args.chain:
        print("| stage | frames | wall-clock [h] | final policy noise |\n|---|---:|---:|---:|")
        log = chain_training_logs([read_training_log(r) for r in args.runs])
        for row in stage_summary(log if args.max_frames is None else truncate_log(log, args.max_frames)):
            print(f"| {row['stage']} | {row['frames']:,} | {row['hours']:.2f} | {row['final_noise']:.3f} |")


if __name__ == "__main__":
    main()
