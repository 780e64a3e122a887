"""fault_curves: a study=robustness evaluation read back as success per fault and level,
from the study the summary names, and drawn."""

from __future__ import annotations

import csv

import pytest

from sparsevis.evaluation import fault_curves
from sparsevis.evaluation.scenarios import load_study


def _summary(study, success):
    return [{"scenario": s.name, "episodes": 20, "success_rate": success(s)} for s in study.scenarios]


def test_each_fault_gets_its_three_levels_in_the_studys_order_beside_the_fault_free_row():
    study = load_study("robustness")
    rows = fault_curves.fault_rows(_summary(study, lambda s: 0.5 if s.sensor_faults else 0.9), study)
    dropout = [r for r in rows if r["base"] == "stairs_v06" and r["fault"] == "dropout"]
    assert [(r["level"], r["setting"]) for r in dropout] == [(1, "p 0.05"), (2, "p 0.2"), (3, "p 0.5")]
    latency = [r["setting"] for r in rows if r["base"] == "flat_vx05" and r["fault"] == "latency"]
    assert latency == ["steps 1", "steps 3", "steps 10"]
    clean = [r for r in rows if r["fault"] == "none"]
    assert [(r["base"], r["level"], r["success_rate"]) for r in clean] == [
        ("stairs_v06", 0, 0.9),
        ("flat_vx05", 0, 0.9),
    ]
    assert len(rows) == 2 * (1 + 6 * 3)


def test_each_physical_change_is_a_line_of_three_levels_and_a_push_counts_once():
    study = load_study("dynamics")
    rows = fault_curves.fault_rows(_summary(study, lambda s: 0.5), study)
    friction = [
        (r["level"], r["setting"]) for r in rows if r["base"] == "stairs_v06" and r["fault"] == "friction_scale"
    ]
    assert friction == [(1, "0.7"), (2, "0.5"), (3, "0.3")]
    push = [(r["level"], r["setting"]) for r in rows if r["base"] == "flat_vx05" and r["fault"] == "push_velocity"]
    assert push == [(1, "0.3"), (2, "0.6"), (3, "1")]
    assert {r["fault"] for r in rows} == {
        "none",
        "friction_scale",
        "payload_kg",
        "motor_strength",
        "ray_pitch_deg",
        "push_velocity",
    }
    assert len(rows) == 2 * (1 + 5 * 3)


def test_a_subset_of_rows_keeps_the_studys_levels_and_a_foreign_row_is_refused():
    study = load_study("robustness")
    severe = [{"scenario": "stairs_v06_spikes_p0p2", "episodes": 20, "success_rate": 0.1}]
    (row,) = fault_curves.fault_rows(severe, study)
    assert (row["fault"], row["level"], row["setting"]) == ("spikes", 3, "p 0.2")
    with pytest.raises(ValueError, match=r"\['stairs_v99'\] are not scenarios of study 'robustness'"):
        fault_curves.fault_rows([{"scenario": "stairs_v99", "episodes": 1, "success_rate": 0.0}], study)


def test_the_command_line_writes_the_table_and_the_figure_and_keeps_them(tmp_path):
    study = load_study("robustness")
    from sparsevis.evaluation import records

    records.write_json(str(tmp_path / "summary.json"), {"study": "robustness", "rows": _summary(study, lambda s: 0.7)})
    fault_curves.main([str(tmp_path)])
    with open(tmp_path / "fault_curves.csv", newline="") as f:
        assert len(list(csv.DictReader(f))) == 38
    assert (tmp_path / "fault_curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(SystemExit):  # an earlier figure is not overwritten unasked
        fault_curves.main([str(tmp_path)])
    fault_curves.main([str(tmp_path), "--overwrite"])
