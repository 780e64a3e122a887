"""Markdown tables: the paper's columns and cell formats, from summary rows."""

from __future__ import annotations

import math

from sparsevis.evaluation import tables
from sparsevis.evaluation.scenarios import load_study


def _row(name, label, success, **stats):
    row = {"scenario": name, "label": label, "success_rate": success, "noise_std": 0.0}
    for t in ("vx", "vy", "yaw"):
        row.update({f"{t}_mse": 0.0, f"{t}_mean": 0.0, f"{t}_std": 0.0})
    row.update(stats)
    return row


def test_rates_and_cells_are_formatted_like_the_paper():
    assert tables.format_rate(1.0) == "100%"
    assert tables.format_rate(56 / 60) == "93.33%"
    assert tables.format_rate(0.5167) == "51.67%"
    assert tables.format_rate(math.nan) == "n/a"
    assert tables.format_cell(0.0312, -0.0049, 0.139) == "0.03, 0.00 \u00b1 0.14"
    assert tables.format_cell(0.02, -0.013, 0.13) == "0.02, -0.01 \u00b1 0.13"


def test_table3_layout_has_the_papers_columns_and_rows_in_study_order():
    study = load_study("table3")
    summaries = {
        n: _row(n, study.scenario(n).label, 1.0, vx_mse=0.0304, vx_mean=0.02, vx_std=0.14) for n in reversed(study.rows)
    }
    md = tables.study_table(study, summaries)
    assert tables.parse_header(md) == ["Task", "Success Rate", "v\u0304x [m/s]", "v\u0304y [m/s]", "\u03c8\u0304 [deg]"]
    body = [line for line in md.splitlines() if line.startswith("| ")][1:]
    assert len(body) == 17
    assert (
        body[0]
        == "| Stairs, vx = 0.8, vy = 0 | 100% | 0.03, 0.02 \u00b1 0.14 | 0.00, 0.00 \u00b1 0.00 | 0.00, 0.00 \u00b1 0.00 |"
    )
    assert body[-1].startswith("| Flat ground, vx = -0.5, vy = -0.3 |")


def test_table4_rows_are_noise_levels_with_ratio_cells():
    study = load_study("table4")
    summaries = {}
    for n in (*study.rows, "stairs_v06"):
        s = study.scenario(n)
        r = _row(n, s.label, 1.0, noise_std=s.noise_std)
        r.update({f"ratio_{t}_{k}": 1.5 for t in ("vx", "vy", "yaw") for k in ("mse", "mean", "std")})
        summaries[n] = r
    md = tables.study_table(study, summaries)
    assert tables.parse_header(md) == [
        "Exteroceptive Noise \u03c3n [m]",
        "Success Rate",
        "Ratio v\u0304x [-]",
        "Ratio v\u0304y [-]",
        "Ratio \u03c8\u0304 [-]",
    ]
    labels = [line.split(" | ")[0].strip("| ") for line in md.splitlines() if line.startswith("| ")][1:]
    assert labels == ["0.01", "0.03", "0.07", "0.11", "0.15"]  # the reference row is not shown
    assert "1.50, 1.50 \u00b1 1.50" in md


def test_table5_and_ablation_layouts():
    study = load_study("table5")
    md = tables.study_table(study, {n: _row(n, study.scenario(n).label, 47 / 60) for n in study.rows})
    assert tables.parse_header(md) == ["Terrain", "Success Rate"]
    assert "| Alternating stairs (first block) | 78.33% |" in md

    abl = load_study("ablation")
    summaries = {s.name: _row(s.name, s.label, 0.0 if s.ablate and min(s.ablate) <= 7 else 1.0) for s in abl.scenarios}
    md = tables.study_table(abl, summaries)
    header = tables.parse_header(md)
    assert header[0] == "Ablated rays" and header[1] == "Stairs, vx = 0.8, vy = 0" and len(header) == 11
    rows = {line.split(" | ")[0].strip("| "): line for line in md.splitlines()[4:] if line.startswith("| ")}
    assert list(rows) == ["none", *map(str, range(1, 12)), "8-11"]
    assert rows["3"].count("| 0% ") == 10 and rows["8-11"].count("| 100% ") == 10
