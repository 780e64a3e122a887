"""Success under each sensor fault or physical change by severity: a ``study=robustness`` or
``study=dynamics`` evaluation (any study whose grid varies ``sensor_faults`` or ``dynamics``)
as one panel per base scenario, one line per fault over its levels in the study's order, the
fault-free row as a dashed line::

    python -m sparsevis.evaluate study=robustness checkpoint=anymal_b_delta out=runs/eval/robust
    python -m sparsevis.evaluation.fault_curves runs/eval/robust      # -> fault_curves.csv / .png

The rows' faults are read from the study the evaluation names (``summary.json``'s ``study``),
so the summary needs no extra columns.
"""

from __future__ import annotations

import argparse
import csv
import os
from typing import Any, Mapping, Sequence

from sparsevis.evaluation import records
from sparsevis.evaluation.scenarios import Study, load_study, range_text

__all__ = ["fault_rows", "write_fault_curves", "main"]

CSV_COLUMNS = ("base", "fault", "level", "setting", "episodes", "success_rate")


def _setting(params: Any) -> str:
    """``{"p": 0.2}`` -> ``"p 0.2"``; a physical change's ``[0.5, 0.5]`` -> ``"0.5"``."""
    if not isinstance(params, Mapping):
        return range_text(params)
    return ", ".join(f"{k} {v:g}" if isinstance(v, (int, float)) else f"{k} {v}" for k, v in params.items())


def _faults(s) -> dict[str, Any]:
    """A scenario's faults by name: its sensor faults' sections and its physical changes
    (``dynamics``) by key; a push counts once, as ``push_velocity``."""
    dynamics = {k: v for k, v in s.dynamics.items() if k != "push_interval_s"}
    return {**s.sensor_faults, **dynamics}


def fault_rows(summary_rows: Sequence[Mapping[str, Any]], study: Study) -> list[dict]:
    """One row per (base scenario, fault, level): the fault's ``level`` (1, 2, ... in the
    study's order), its ``setting`` (e.g. ``"p 0.2"``) and the row's success; a fault-free
    row is fault ``"none"``, level 0. Rows of scenarios the study lacks are refused."""
    by_name, level, count = {s.name: s for s in study.scenarios}, {}, {}
    for s in study.scenarios:  # a fault's levels in the study's order, whichever rows were run
        for fault in _faults(s):
            count[s.base, fault] = level[s.name, fault] = count.get((s.base, fault), 0) + 1
    unknown = [r["scenario"] for r in summary_rows if r["scenario"] not in by_name]
    if unknown:
        raise ValueError(f"rows {unknown} are not scenarios of study {study.name!r}")
    out = []
    for r in summary_rows:
        s = by_name[r["scenario"]]
        base = s.base or s.name
        if not _faults(s):
            out.append({"base": base, "fault": "none", "level": 0, "setting": "", **_result(r)})
        for fault, params in _faults(s).items():
            out.append(
                {"base": base, "fault": fault, "level": level[s.name, fault], "setting": _setting(params), **_result(r)}
            )
    return out


def _result(row: Mapping[str, Any]) -> dict:
    return {"episodes": int(row["episodes"]), "success_rate": float(row["success_rate"])}


def write_fault_curves(rows: Sequence[dict], out: str, *, overwrite: bool = False, dpi: int = 150) -> dict:
    """``fault_curves.csv`` and ``fault_curves.png`` in ``out`` (refused if there already,
    unless ``overwrite``); returns their paths."""
    from sparsevis.evaluation.plots import plt, save_figure

    paths = {"csv": os.path.join(out, "fault_curves.csv"), "png": os.path.join(out, "fault_curves.png")}
    if not overwrite and any(os.path.exists(p) for p in paths.values()):
        raise FileExistsError(f"{out!r} already holds fault_curves.csv / .png; pass --overwrite to replace them")
    with open(paths["csv"], "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    bases = list(dict.fromkeys(r["base"] for r in rows))
    faults = list(dict.fromkeys(r["fault"] for r in rows if r["fault"] != "none"))
    fig, axes = plt.subplots(1, len(bases), figsize=(4.2 * len(bases), 3.6), dpi=dpi, squeeze=False, sharey=True)
    for ax, base in zip(axes[0], bases):
        clean = [r for r in rows if r["base"] == base and r["fault"] == "none"]
        if clean:
            ax.axhline(100 * clean[0]["success_rate"], color="k", ls="--", lw=1, label="no fault")
        for i, fault in enumerate(faults):
            pts = sorted(
                (r["level"], r["success_rate"], r["setting"]) for r in rows if r["base"] == base and r["fault"] == fault
            )
            if pts:
                label = f"{fault} ({' / '.join(p[2] for p in pts)})"
                ax.plot([p[0] for p in pts], [100 * p[1] for p in pts], marker="o", color=f"C{i}", label=label)
        ax.set_title(base, fontsize=9)
        ax.set_xticks([1, 2, 3], ["mild", "moderate", "severe"])
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success [%]")
    axes[0][-1].legend(fontsize=6, loc="lower left")
    fig.tight_layout()
    save_figure(fig, paths["png"], dpi)
    return paths


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m sparsevis.evaluation.fault_curves",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("eval_dir", help="an evaluation's out= directory (its summary.json)")
    parser.add_argument("--out", help="where fault_curves.csv / .png go (default: eval_dir)")
    parser.add_argument("--overwrite", action="store_true", help="replace earlier fault_curves files")
    args = parser.parse_args(argv)
    summary_path = os.path.join(args.eval_dir, "summary.json")
    if not os.path.isfile(summary_path):
        parser.error(f"{args.eval_dir!r} holds no summary.json (an evaluation's out= directory)")
    summary = records.read_json(summary_path)
    try:
        rows = fault_rows(summary["rows"], load_study(summary["study"]))
        paths = write_fault_curves(rows, args.out or args.eval_dir, overwrite=args.overwrite)
    except (ValueError, FileExistsError) as err:
        parser.error(str(err))
    print(f"{paths['csv']}\n{paths['png']}")


if __name__ == "__main__":
    main()
