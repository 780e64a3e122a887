"""Markdown tables laid out like the paper's, from summary rows (``records.scenario_summary``).

Layouts (the columns are exactly the paper's):

* ``table3`` (Table III): ``Task | Success Rate | v̄x [m/s] | v̄y [m/s] | ψ̄ [deg]``, error
  cells ``MSE, mean ± std``.
* ``table4`` (Table IV): ``Exteroceptive Noise σn [m] | Success Rate | Ratio v̄x [-] |
  Ratio v̄y [-] | Ratio ψ̄ [-]``, cells ``MSE ratio, mean ratio ± std ratio`` to the reference.
* ``table5`` (Table V): ``Terrain | Success Rate``.
* ``turning``: ``Task | Success Rate | v̄x [m/s] | v̄y [m/s] | ψ̇ [deg/s]`` (ψ̄ is pinned to the
  lead by construction in this test, so the achieved yaw rate, ``mean ± std``, replaces it).
* ``ablation``: ``Ablated rays | <task> | ...``: success rates, one row per ablated ray set
  (``none`` = the unablated task), one column per task.

Numbers: success rates in percent with up to two decimals (``100%``, ``93.33%``), errors with
two decimals, ``n/a`` where undefined (e.g. no counted steps).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

from sparsevis.evaluation.scenarios import Study, ablate_tag

__all__ = ["COLUMNS", "markdown_table", "study_table", "format_rate", "format_cell", "parse_header"]

VX, VY, PSI = "v\u0304x", "v\u0304y", "\u03c8\u0304"
COLUMNS = {
    "table3": ["Task", "Success Rate", f"{VX} [m/s]", f"{VY} [m/s]", f"{PSI} [deg]"],
    "table4": [
        "Exteroceptive Noise \u03c3n [m]",
        "Success Rate",
        f"Ratio {VX} [-]",
        f"Ratio {VY} [-]",
        f"Ratio {PSI} [-]",
    ],
    "table5": ["Terrain", "Success Rate"],
    "turning": ["Task", "Success Rate", f"{VX} [m/s]", f"{VY} [m/s]", "\u03c8\u0307 [deg/s]"],
}


def _num(x, digits: int = 2) -> str:
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    s = f"{float(x):.{digits}f}"
    return "0." + "0" * digits if s == "-0." + "0" * digits else s


def format_rate(x) -> str:
    """``1.0`` -> ``100%``, ``0.9333`` -> ``93.33%``, ``0.5`` -> ``50%``."""
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    s = f"{100 * float(x):.2f}".rstrip("0").rstrip(".")
    return f"{s}%"


def format_cell(mse, mean, std) -> str:
    """``MSE, mean ± std``."""
    return f"{_num(mse)}, {_num(mean)} \u00b1 {_num(std)}"


def markdown_table(columns: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    esc = lambda c: str(c).replace("|", "\\|")  # noqa: E731
    lines = [
        "| " + " | ".join(esc(c) for c in columns) + " |",
        "|" + "|".join(":---:" if i else ":---" for i in range(len(columns))) + "|",
    ]
    lines += ["| " + " | ".join(esc(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def parse_header(markdown: str) -> list[str]:
    """The header cells of the first table of a Markdown text (for tests and tools)."""
    for line in markdown.splitlines():
        if line.startswith("|"):
            return [c.strip() for c in line.strip().strip("|").split(" | ")]
    raise ValueError("no Markdown table found")


def _error_cells(row: Mapping, prefix: str = "") -> list[str]:
    return [
        format_cell(row.get(f"{prefix}{t}_mse"), row.get(f"{prefix}{t}_mean"), row.get(f"{prefix}{t}_std"))
        for t in ("vx", "vy", "yaw")
    ]


def table_rows(layout: str, study: Study, summaries: Mapping[str, Mapping]) -> tuple[list[str], list[list[str]]]:
    """(columns, rows) of ``study`` in ``layout`` from ``{scenario name: summary row}``."""
    shown = [summaries[n] for n in study.rows if n in summaries]
    if layout == "table3":
        return COLUMNS[layout], [[r["label"], format_rate(r["success_rate"]), *_error_cells(r)] for r in shown]
    if layout == "table4":
        return COLUMNS[layout], [
            [f"{float(r['noise_std']):g}", format_rate(r["success_rate"]), *_error_cells(r, "ratio_")] for r in shown
        ]
    if layout == "table5":
        return COLUMNS[layout], [[r["label"], format_rate(r["success_rate"])] for r in shown]
    if layout == "turning":
        return COLUMNS[layout], [
            [
                r["label"],
                format_rate(r["success_rate"]),
                *_error_cells(r)[:2],
                f"{_num(r.get('yaw_rate_mean'))} \u00b1 {_num(r.get('yaw_rate_std'))}",
            ]
            for r in shown
        ]
    if layout == "ablation":
        bases = [s for s in study.scenarios if s.base is None]
        variants: list[str] = ["none"]
        for s in study.scenarios:
            if s.base is not None:
                tag = ablate_tag(s.variant.get("ablate", s.ablate))
                if tag not in variants:
                    variants.append(tag)
        if not any(s.base is None and s.name in summaries for s in study.scenarios):
            variants.remove("none")
        cell: dict[tuple[str, str], str] = {}
        for s in study.scenarios:
            if s.name not in summaries:
                continue
            base = s.base or s.name
            tag = ablate_tag(s.variant.get("ablate", s.ablate)) if s.base else "none"
            cell[(tag, base)] = format_rate(summaries[s.name]["success_rate"])
        cols = [b for b in bases if any((v, b.name) in cell for v in variants)]
        return (
            ["Ablated rays", *[b.label for b in cols]],
            [[v, *[cell.get((v, b.name), "") for b in cols]] for v in variants],
        )
    raise ValueError(f"unknown table layout {layout!r}")


def study_table(study: Study, summaries: Mapping[str, Mapping], *, notes: Sequence[str] = ()) -> str:
    """The Markdown document of a study: caption, table, notes."""
    columns, rows = table_rows(study.layout, study, summaries)
    text = f"**{study.title}**\n\n" + markdown_table(columns, rows)
    if notes:
        text += "\n" + "\n".join(f"- {n}" for n in notes) + "\n"
    return text
