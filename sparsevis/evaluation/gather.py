"""Gather the summaries of a multirun into one table.

    python -m sparsevis.evaluate -m policy=... scenario=stairs_v06 noise_std=0,0.01,0.03
    python -m sparsevis.evaluation.gather runs/eval/multirun/<date> [--reference noise_std=0]

Reads every ``summary.json`` below the directory (one per job; ``evaluate`` writes it with the
job's command-line overrides), and writes ``gathered.csv`` (every summary row, with ``run``
= the job directory relative to the multirun directory and ``overrides``) and
``gathered.md``: a Table III-style table whose first column is the job's overrides (those
not shared by every job) and the scenario. With ``--reference OVERRIDE`` (one ``key=value`` exactly as on the command line)
the rows are also divided by the row of the job that had this override (Table IV ratios)
and the Markdown uses Table IV's columns.
"""

from __future__ import annotations

import argparse
import glob
import os
import sys
from typing import Sequence

from sparsevis.evaluation import records, tables

__all__ = ["gather", "main"]


def _job_overrides(summary: dict) -> str:
    keep = [o for o in summary.get("overrides", []) if not o.startswith(("out=", "hydra."))]
    return " ".join(keep)


def gather(multirun_dir: str, *, reference: str | None = None, out: str | None = None) -> dict:
    """Collect the job summaries; returns ``{"rows", "markdown", "csv", "md"}``."""
    paths = sorted(glob.glob(os.path.join(multirun_dir, "**", "summary.json"), recursive=True))
    if not paths:
        raise FileNotFoundError(f"no summary.json below {multirun_dir!r}")
    rows = []
    for path in paths:
        summary = records.read_json(path)
        run = os.path.relpath(os.path.dirname(path), multirun_dir)
        for row in summary["rows"]:
            rows.append({"run": run, "overrides": _job_overrides(summary), **row})
    if reference is not None:
        refs = [r for r in rows if reference in r["overrides"].split()]
        if len(refs) != 1:
            raise ValueError(
                f"--reference {reference!r} matches {len(refs)} rows (need exactly 1): {[r['overrides'] for r in refs]}"
            )
        for r in rows:
            records.add_ratios(r, {k: (float("nan") if v is None else v) for k, v in refs[0].items()})
    common = set.intersection(*(set(r["overrides"].split()) for r in rows)) if rows else set()

    def label(r: dict) -> str:  # the overrides that tell the jobs apart
        own = " ".join(o for o in r["overrides"].split() if o not in common)
        return f"{own or r['run']}: {r['label']}"

    if reference is None:
        cols = ["Run"] + tables.COLUMNS["table3"][1:]
        body = [
            [
                label(r),
                tables.format_rate(r["success_rate"]),
                *[
                    tables.format_cell(r.get(f"{t}_mse"), r.get(f"{t}_mean"), r.get(f"{t}_std"))
                    for t in ("vx", "vy", "yaw")
                ],
            ]
            for r in rows
        ]
    else:
        cols = ["Run"] + tables.COLUMNS["table4"][1:]
        body = [
            [
                label(r),
                tables.format_rate(r["success_rate"]),
                *[
                    tables.format_cell(r.get(f"ratio_{t}_mse"), r.get(f"ratio_{t}_mean"), r.get(f"ratio_{t}_std"))
                    for t in ("vx", "vy", "yaw")
                ],
            ]
            for r in rows
        ]
    markdown = f"**Multirun {os.path.abspath(multirun_dir)}**\n\n" + tables.markdown_table(cols, body)
    out = out or multirun_dir
    os.makedirs(out, exist_ok=True)
    csv_path, md_path = os.path.join(out, "gathered.csv"), os.path.join(out, "gathered.md")
    records.write_csv(csv_path, rows)
    with open(md_path, "w") as f:
        f.write(markdown)
    return {"rows": rows, "markdown": markdown, "csv": csv_path, "md": md_path}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sparsevis.evaluation.gather", description="Gather a multirun's evaluation summaries."
    )
    parser.add_argument("multirun_dir")
    parser.add_argument(
        "--reference", default=None, help="one override of the reference job, e.g. noise_std=0.0 (Table IV ratios)"
    )
    parser.add_argument("--out", default=None, help="output directory (default: the multirun dir)")
    args = parser.parse_args(argv)
    try:
        result = gather(args.multirun_dir, reference=args.reference, out=args.out)
    except (FileNotFoundError, ValueError) as err:
        print(f"gather: error: {err}", file=sys.stderr)
        return 2
    print(result["markdown"])
    print(f"wrote {result['csv']} and {result['md']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
