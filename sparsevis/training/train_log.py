"""``train_log.csv``: one row per iteration, kept across resumes (a log written before a
column was added is rewritten under today's header; rows after the checkpoint a run resumes
from are dropped), its floats to six significant digits."""

from __future__ import annotations

import csv
import os
import sys
from pathlib import Path
from typing import Mapping

from sparsevis.band_log import BAND_COLUMNS
from sparsevis.envs.terrain import TRAINING_TERRAINS

# The log splits falls by the training terrains (an obstacle's falls are otherwise lost in
# the flat-ground majority).
LOG_COLUMNS = (
    "iteration",
    "frames",
    "stage",
    "stage_frames",
    "episode_return",
    "episode_length",
    "falls_per_1k_steps",
    "success_rate",
    "policy_loss",
    "value_loss",
    "entropy_loss",
    "policy_noise",
    "fps",
    "real_time_factor",
    "collect_s",
    "update_s",
    "wall_time_s",
    *(f"reward_{k}" for k in ("torque", "joint_velocity", "orientation", "velocity", "heading")),
    *(f"falls_per_1k_steps_{k}" for k in TRAINING_TERRAINS),
    *(f"terrain_level_{k}" for k in TRAINING_TERRAINS if k != "flat"),
    # added later (appended: older logs are rewritten under this header on resume)
    "reward_collision",
    *BAND_COLUMNS,
    "reward_feet_air_time",
    "reward_base_height",
    "reward_hip_height",
    "learning_rate",  # the optimizer's after the update (algo.desired_kl adapts it)
    "approx_kl",  # mean KL(old || current) of the update's minibatches, with algo.desired_kl
    "symmetry_loss",  # the mirror loss of algo.symmetry=augment_and_loss (0 with augment)
    "reward_feet_stumble",
    "reward_feet_clearance",
)


class CSVLog:
    """Appends one row per iteration to ``train_log.csv`` (kept across resumes).

    The run owns its log: if the file at ``path`` is deleted or replaced while the run writes
    it (a ``git checkout`` or ``git stash`` of a tracked run, a sync tool), the rows would go
    on into the deleted file and be lost at exit; instead the next write puts the run's whole
    log back at ``path`` and keeps the file found there as ``<name>.replaced-<n>``."""

    def __init__(self, path: Path, extra=None):
        self.path, self.extra = path, extra
        new = not path.exists()
        if not new:
            _upgrade_log_header(path)
        self._open()
        if new:
            self._writer.writeheader()

    def _open(self) -> None:
        self._file = open(self.path, "a+", newline="")  # a+: its own rows can be read back
        self._writer = csv.DictWriter(self._file, fieldnames=LOG_COLUMNS)

    def write(self, row: Mapping) -> None:
        if _replaced(self.path, self._file):
            self._restore()
        self._writer.writerow({k: compact(row.get(k, "")) for k in LOG_COLUMNS})
        self._file.flush()
        if self.extra is not None:
            for key, value in row.items():
                if isinstance(value, (int, float)) and key != "iteration":
                    self.extra.log_scalar(key, value, step=int(row["frames"]))

    def _restore(self) -> None:
        """Put this run's log back at ``path``; whatever replaced it is kept beside it."""
        self._file.seek(0)
        rows = list(csv.DictReader(self._file))
        kept = _keep_aside(self.path)
        _rewrite_log(self.path, rows)
        self._file.close()
        self._open()
        where = f"; the file found there is kept as {kept.name}" if kept else ""
        print(
            f"sparsevis.train: {self.path} was deleted or replaced while the run wrote it: "
            f"its rows are written back{where}",
            file=sys.stderr,
            flush=True,
        )

    def close(self) -> None:
        self._file.close()
        if self.extra is not None:  # flush and close the event file / finish the W&B run
            self.extra.close()


#: Significant digits of a logged float: a log is read for curves, not to restore state (the
#: checkpoint holds that), and 17 digits made the stairs line's log grow 70 kB per 1M frames.
LOG_DIGITS = 6


def compact(value):
    """A float of a log row (or its text, from an older log) to ``LOG_DIGITS`` significant
    digits; anything else (an int, an empty cell, a stage name) as it is."""
    if isinstance(value, str) and value and any(c in value for c in ".eE"):
        try:
            value = float(value)
        except ValueError:
            return value
    return f"{value:.{LOG_DIGITS}g}" if isinstance(value, float) else value


def _replaced(path: Path, file) -> bool:
    """Whether ``path`` no longer names the file open as ``file`` (deleted, or another file)."""
    try:
        now = os.stat(path)
    except FileNotFoundError:
        return True
    held = os.fstat(file.fileno())
    return (now.st_dev, now.st_ino) != (held.st_dev, held.st_ino)


def _keep_aside(path: Path) -> Path | None:
    """Rename the file at ``path`` (if any) to the first free ``<name>.replaced-<n>``."""
    if not path.exists():
        return None
    n = 1
    while path.with_name(f"{path.name}.replaced-{n}").exists():
        n += 1
    aside = path.with_name(f"{path.name}.replaced-{n}")
    os.rename(path, aside)
    return aside


def _rewrite_log(path: Path, rows) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=LOG_COLUMNS)
        writer.writeheader()
        writer.writerows({k: compact(r.get(k, "")) for k in LOG_COLUMNS} for r in rows)
    os.replace(tmp, path)


def _upgrade_log_header(path: Path) -> None:
    """Rewrite a log written before a column was added under today's header (its rows keep
    their values; the new columns stay empty), so that resumed rows line up with the header."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if tuple(reader.fieldnames or ()) == LOG_COLUMNS:
            return
        rows = list(reader)
    _rewrite_log(path, rows)


def truncate_log(path: Path, last_iteration: int) -> None:
    """Drop the rows logged after the checkpoint a run resumes from (atomically)."""
    if not path.exists():
        return
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    keep = [r for r in rows if int(r["iteration"]) <= last_iteration]
    if len(keep) == len(rows):
        return
    _rewrite_log(path, keep)
