"""``python -m sparsevis.bench compare --baseline TREE``: the training loop of two source trees
side by side, in one run.

Each tree (a checkout of this repository, e.g. ``git worktree add /tmp/base <commit>``) runs
``python -m sparsevis.train`` from scratch on its own code and its own ``conf/`` for
``--frames`` frames; the figure is the loop's frames/s from ``train_log.csv`` (frames over
collection + update seconds), leaving out the first iteration (worker start-up). Runs
alternate between the trees (A B A B ...) so that a slow spell of the machine hits both, and
each variant's median is compared with the baseline's.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Sequence

import numpy as np

from sparsevis.bench.report import Table


def package_overlay(tree: Path, into: Path) -> Path:
    """A directory that imports ``sparsevis`` from ``tree`` with the tree's own configs and
    policies (installed as ``sparsevis.conf`` / ``sparsevis.policies``, so a plain
    ``PYTHONPATH=tree`` would take another install's ``conf/``)."""
    pkg = into / "sparsevis"
    pkg.mkdir(parents=True)
    for entry in (tree / "sparsevis").iterdir():
        (pkg / entry.name).symlink_to(entry.resolve())
    for name in ("conf", "policies"):
        if not (pkg / name).exists():
            (pkg / name).symlink_to((tree / name).resolve())
    return into


def train_fps(tree: Path, frames: int, overrides: Sequence[str], workdir: Path) -> float:
    """Loop frames/s of one ``python -m sparsevis.train`` run of ``tree`` (first iteration left out)."""
    scratch = Path(tempfile.mkdtemp(prefix="train-", dir=workdir))
    run_dir = scratch / "run"  # train refuses an existing run directory: let it make this one
    overlay = package_overlay(tree, scratch / "pkg")
    env = {**os.environ, "PYTHONPATH": str(overlay), "MUJOCO_GL": "disable"}
    cmd = [
        sys.executable,
        "-m",
        "sparsevis.train",
        f"run_dir={run_dir}",
        f"total_frames={frames}",
        "progress=false",
        *overrides,
    ]
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} in {tree} failed:\n{proc.stderr[-3000:]}")
    with open(run_dir / "train_log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    cumulative = [0.0] + [float(r["frames"]) for r in rows]
    timed = [
        (cumulative[k + 1] - cumulative[k], float(r["collect_s"]) + float(r["update_s"])) for k, r in enumerate(rows)
    ][1:]
    if not timed:
        raise ValueError(f"--frames={frames} gives one iteration; the first is left out, so ask for more")
    return sum(n for n, _ in timed) / sum(s for _, s in timed)


def compare(
    baseline: Path,
    variants: Sequence[tuple[str, Path, Sequence[str]]],
    frames: int,
    repeats: int,
    common: Sequence[str] = (),
) -> Table:
    """``variants``: (label, tree, overrides); the baseline runs with ``common`` only."""
    runs = [("baseline", baseline, list(common))] + [(lbl, t, [*common, *o]) for lbl, t, o in variants]
    fps = {label: [] for label, _, _ in runs}
    with tempfile.TemporaryDirectory(prefix="sparsevis-compare-") as tmp:
        for _ in range(repeats):
            for label, tree, overrides in runs:
                fps[label].append(train_fps(Path(tree), frames, overrides, Path(tmp)))
    base = float(np.median(fps["baseline"]))
    table = Table(
        f"python -m sparsevis.bench compare --baseline {baseline}",
        f"training loop from scratch, {frames:,} frames per run, median of {repeats} "
        "alternating runs; seconds per 10,000 frames",
    )
    for label, tree, overrides in runs:
        med = float(np.median(fps[label]))
        table.row(
            f"{label}: {tree} {' '.join(overrides)}".strip(),
            1e4 / med,
            rate=f"{med:,.0f} frames/s = {med / base:.2f}x the baseline "
            f"(runs: {', '.join(f'{v:,.0f}' for v in fps[label])})",
        )
    return table
