"""Success against training frames: the evaluations of a run's snapshots, gathered per run.

A training with ``snapshot_every=K`` keeps ``checkpoints/frames_<N>.pt``; evaluating several
of them (one ``out`` directory each) shows how a run learns, where one checkpoint is one
noisy point of a policy that changes every update::

    for f in runs/A/checkpoints/frames_*.pt; do
      python -m sparsevis.evaluate checkpoint=$f study=risers repetitions=20 out=runs/eval/A/$(basename $f .pt)
    done
    python -m sparsevis.evaluation.curves runs/eval/A runs/eval/B --labels A B --out runs/eval/curves

Reads every ``evaluation.json`` (the policy's training frames, ``meta.frames``) with its
``summary.json`` below the given directories (one directory per run), and writes
``curves.csv`` (run, frames, scenario, label, episodes, success_rate) and ``curves.png``
(one panel per scenario, success against frames, one line per run).

A campaign whose runs each start (``init_from``) from another run's snapshot lines up on one
axis with ``--offsets``: per directory, the frames its run started from.  Directories with
the same label make one line (one run's snapshots evaluated into several places)::

    python -m sparsevis.evaluation.curves runs/eval/A runs/eval/B --labels A "B (from A's 15M)" \
      --offsets 0 15e6 --out runs/eval/campaign
"""

from __future__ import annotations

import argparse
import csv
import glob
import math
import os
from typing import Sequence

from sparsevis.evaluation import records

__all__ = ["read_curves", "write_curves", "main"]

CSV_COLUMNS = ("run", "frames", "scenario", "label", "episodes", "success_rate")


#: The longest legend label that three columns fit across the figure.
LEGEND_LABEL_CHARS = 40


def read_curves(run_dir: str, run: str | None = None, offset: int = 0) -> list[dict]:
    """One row per (evaluated snapshot, scenario) below ``run_dir``, sorted by frames;
    ``offset``: frames added to each snapshot's (those its run started from)."""
    rows = []
    for manifest_path in glob.glob(os.path.join(run_dir, "**", "evaluation.json"), recursive=True):
        manifest = records.read_json(manifest_path)
        frames = (manifest.get("meta") or {}).get("frames")
        summary_path = os.path.join(os.path.dirname(manifest_path), "summary.json")
        if frames is None or not os.path.exists(summary_path):
            continue  # a scripted policy (no training frames) or an interrupted evaluation
        for row in records.read_json(summary_path)["rows"]:
            rows.append(
                {
                    "run": run or os.path.basename(os.path.normpath(run_dir)),
                    "frames": int(frames) + int(offset),
                    "scenario": row["scenario"],
                    "label": row["label"],
                    "episodes": int(row["episodes"]),
                    "success_rate": float(row["success_rate"]),
                }
            )
    if not rows:
        raise FileNotFoundError(
            f"no evaluation of a trained snapshot below {run_dir!r} "
            "(evaluation.json with meta.frames, beside summary.json)"
        )
    return sorted(rows, key=lambda r: (r["frames"], r["scenario"]))


def write_curves(
    rows: Sequence[dict], out: str, *, overwrite: bool = False, width: int = 1200, height: int = 900, dpi: int = 150
) -> dict:
    """``curves.csv`` and ``curves.png`` in ``out`` (refused if there already, unless
    ``overwrite``); returns their paths."""
    from sparsevis.evaluation.plots import plt, save_figure

    csv_path = os.path.join(out, "curves.csv")
    if not overwrite and any(os.path.exists(os.path.join(out, n)) for n in ("curves.csv", "curves.png")):
        raise FileExistsError(f"{out!r} already holds curves.csv / curves.png; pass --overwrite to replace them")
    os.makedirs(out, exist_ok=True)
    with open(csv_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    cols = min(3, len(scenarios))
    nrows = math.ceil(len(scenarios) / cols)
    fig, axes = plt.subplots(
        nrows, cols, figsize=(width / dpi, height / dpi), dpi=dpi, squeeze=False, sharex=True, sharey=True
    )
    runs = list(dict.fromkeys(r["run"] for r in rows))
    colours = {run: f"C{i % 10}" for i, run in enumerate(runs)}  # a run keeps its colour in every panel
    for ax, scenario in zip(axes.flat, scenarios):
        for run in runs:
            pts = sorted(
                (r["frames"], r["success_rate"]) for r in rows if r["run"] == run and r["scenario"] == scenario
            )
            if pts:
                ax.plot([p[0] / 1e6 for p in pts], [100 * p[1] for p in pts], marker="o", color=colours[run])
        ax.set_title(next(r["label"] for r in rows if r["scenario"] == scenario), fontsize=7)
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(scenarios) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("training frames [M]")
    for ax in axes[:, 0]:
        ax.set_ylabel("success [%]")
    handles = [plt.Line2D([], [], marker="o", color=colours[run]) for run in runs]
    ncol = min(len(runs), 3 if max(map(len, runs)) <= LEGEND_LABEL_CHARS else 2)  # long labels: two columns fit
    fig.legend(handles, runs, loc="lower center", ncol=ncol, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.04 + 0.025 * math.ceil(len(runs) / ncol), 1, 1))
    png_path = save_figure(fig, os.path.join(out, "curves.png"), dpi)
    return {"csv": csv_path, "png": png_path}


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m sparsevis.evaluation.curves",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("run_dirs", nargs="+", help="one directory of snapshot evaluations per run")
    parser.add_argument("--labels", nargs="+", help="a legend label per run directory")
    parser.add_argument(
        "--offsets", nargs="+", type=float, help="per run directory, the frames its run started from (e.g. 15e6)"
    )
    parser.add_argument("--out", required=True, help="where curves.csv and curves.png go")
    parser.add_argument("--overwrite", action="store_true", help="replace an earlier curves.csv / curves.png")
    args = parser.parse_args(argv)
    if args.labels is not None and len(args.labels) != len(args.run_dirs):
        parser.error(f"--labels gives {len(args.labels)} labels for {len(args.run_dirs)} run directories")
    if args.offsets is not None and len(args.offsets) != len(args.run_dirs):
        parser.error(f"--offsets gives {len(args.offsets)} offsets for {len(args.run_dirs)} run directories")
    bad = [x for x in args.offsets or () if not (math.isfinite(x) and x >= 0 and x == int(x))]
    if bad:
        parser.error(f"--offsets {bad[0]!r}: an offset is a whole number of frames >= 0")
    labels = args.labels or [None] * len(args.run_dirs)
    offsets = [int(x) for x in args.offsets or [0] * len(args.run_dirs)]
    try:
        rows = [row for d, label, x in zip(args.run_dirs, labels, offsets) for row in read_curves(d, label, x)]
    except FileNotFoundError as err:
        parser.error(str(err))
    try:
        paths = write_curves(rows, args.out, overwrite=args.overwrite)
    except FileExistsError as err:
        parser.error(str(err))
    print(f"{paths['csv']}\n{paths['png']}")


if __name__ == "__main__":
    main()
