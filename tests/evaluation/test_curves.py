"""Success against training frames (sparsevis/evaluation/curves.py) from snapshot evaluations."""

from __future__ import annotations

import csv
import json

import pytest

from sparsevis.evaluation.curves import main, read_curves, write_curves


def _evaluation(path, frames, rates):
    """An evaluate output directory as evaluate writes it: the manifest with the checkpoint's
    meta, and summary.json with one row per scenario."""
    path.mkdir(parents=True)
    (path / "evaluation.json").write_text(json.dumps({"policy": "checkpoint", "meta": {"frames": frames}}))
    rows = [
        {"scenario": name, "label": f"Stairs {name}", "episodes": 20, "success_rate": rate}
        for name, rate in rates.items()
    ]
    (path / "summary.json").write_text(json.dumps({"study": "risers", "rows": rows}))


def test_rows_carry_the_snapshots_frames_in_order(tmp_path):
    _evaluation(tmp_path / "A" / "frames_2000000", 2_000_000, {"low": 0.9, "high": 0.1})
    _evaluation(tmp_path / "A" / "frames_1000000", 1_000_000, {"low": 0.5, "high": 0.0})
    (tmp_path / "A" / "scripted").mkdir()  # a directory with no trained snapshot is skipped
    rows = read_curves(str(tmp_path / "A"))
    assert [(r["frames"], r["scenario"], r["success_rate"]) for r in rows] == [
        (1_000_000, "high", 0.0),
        (1_000_000, "low", 0.5),
        (2_000_000, "high", 0.1),
        (2_000_000, "low", 0.9),
    ]
    assert {r["run"] for r in rows} == {"A"} and {r["episodes"] for r in rows} == {20}


def test_a_directory_without_snapshot_evaluations_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="no evaluation of a trained snapshot"):
        read_curves(str(tmp_path))


def test_the_cli_writes_one_csv_for_two_runs_and_keeps_an_earlier_one(tmp_path, capsys):
    _evaluation(tmp_path / "A" / "s1", 500_000, {"low": 1.0})
    _evaluation(tmp_path / "B" / "s1", 500_000, {"low": 0.25})
    out = tmp_path / "curves"
    main([str(tmp_path / "A"), str(tmp_path / "B"), "--labels", "control", "critic", "--out", str(out)])
    with open(out / "curves.csv", newline="") as f:
        got = [(r["run"], r["frames"], r["success_rate"]) for r in csv.DictReader(f)]
    assert got == [("control", "500000", "1.0"), ("critic", "500000", "0.25")]
    assert (out / "curves.png").stat().st_size > 0
    with pytest.raises(SystemExit):  # nothing written is replaced unless asked
        main([str(tmp_path / "A"), "--out", str(out)])
    assert "--overwrite" in capsys.readouterr().err
    write_curves(read_curves(str(tmp_path / "A")), str(out), overwrite=True)
    with open(out / "curves.csv", newline="") as f:
        assert [r["run"] for r in csv.DictReader(f)] == ["A"]


def test_offsets_line_up_a_run_started_from_anothers_snapshot_and_one_label_joins_directories(tmp_path):
    """A run started at 15M frames of another: its 3M snapshot is at 18M of the campaign, and
    two directories of one run (same label) make one line, in frame order."""
    _evaluation(tmp_path / "A" / "late", 9_000_000, {"low": 0.8})
    _evaluation(tmp_path / "A2" / "early", 3_000_000, {"low": 0.6})
    _evaluation(tmp_path / "B" / "s1", 3_000_000, {"low": 0.9})
    out = tmp_path / "campaign"
    dirs = [str(tmp_path / d) for d in ("A", "A2", "B")]
    main([*dirs, "--labels", "A", "A", "B", "--offsets", "0", "0", "15e6", "--out", str(out)])
    with open(out / "curves.csv", newline="") as f:
        got = [(r["run"], int(r["frames"])) for r in csv.DictReader(f)]
    assert got == [("A", 9_000_000), ("A", 3_000_000), ("B", 18_000_000)]
    assert read_curves(dirs[2], "B", 15_000_000)[0]["frames"] == 18_000_000


@pytest.mark.parametrize("offsets, message", [(["0"], "gives 1 offsets for 2"), (["0", "-1"], "--offsets -1.0")])
def test_bad_offsets_are_refused_naming_them(tmp_path, capsys, offsets, message):
    for d in ("A", "B"):
        _evaluation(tmp_path / d / "s1", 1_000, {"low": 1.0})
    with pytest.raises(SystemExit):
        main([str(tmp_path / "A"), str(tmp_path / "B"), "--offsets", *offsets, "--out", str(tmp_path / "o")])
    assert message in capsys.readouterr().err and not (tmp_path / "o").exists()
