"""Figures: exact pixel sizes, bands over ragged episodes, training logs in both layouts."""

from __future__ import annotations

import csv
import math

import matplotlib.image as mpimg
import numpy as np
import pytest

from sparsevis.evaluation import plots


def test_band_ignores_episodes_that_have_ended():
    v = np.array([[1.0, 2.0, 3.0], [3.0, 4.0, np.nan]])
    mean, std, count = plots.mean_std_band(v)
    assert mean.tolist() == [2.0, 3.0, 3.0] and std.tolist() == [1.0, 1.0, 0.0]
    assert count.tolist() == [2, 2, 1]


def test_velocity_plot_has_the_requested_size(tmp_path):
    t = np.arange(1, 201) * 0.01
    rng = np.random.default_rng(0)
    series = [
        {
            "label": f"vx = {v}",
            "t": t,
            "vx": v + 0.1 * rng.standard_normal((5, 200)),
            "vy": 0.1 * rng.standard_normal((5, 200)),
            "height": 0.45 + 0.01 * rng.standard_normal((5, 200)),
            "t_reach": 1.2,
        }
        for v in (0.4, 0.6)
    ]
    path = plots.plot_velocities(series, str(tmp_path / "v.png"), width=800, height=600, dpi=100)
    assert mpimg.imread(path).shape[:2] == (600, 800)


def _write_wide_log(path, stages=("warmup", "alpha")):
    # The training engineer's train_log.csv has more columns; only these are read.
    cols = ["iteration", "frames", "stage", "episode_return", "episode_length", "policy_loss", "policy_noise"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for i in range(20):
            w.writerow([i, (i + 1) * 6400, stages[i // 10], i * 1.5, 400, 0.1 - i * 0.001, 1.0 - i * 0.03])


def test_training_log_wide_csv_and_fig5(tmp_path):
    run = tmp_path / "run1"
    run.mkdir()
    _write_wide_log(run / "train_log.csv")
    log = plots.read_training_log(str(run))
    assert log["frames"][-1] == 128000 and log["stage"][10] == "alpha"
    assert log["policy_noise"][0] == pytest.approx(1.0)
    path = plots.plot_training([str(run), str(run)], str(tmp_path / "fig5.png"), width=900, height=900, dpi=100)
    assert mpimg.imread(path).shape[:2] == (900, 900)


def test_chained_runs_continue_frames_and_wall_time_and_split_by_stage():
    """A warm-up run and a run started from its policy read as one curriculum."""
    warm = {
        "frames": np.array([100.0, 200.0]),
        "stage": np.array(["warmup", "warmup"], dtype=object),
        "episode_return": np.array([1.0, 2.0]),
        "policy_loss": np.array([0.1, 0.1]),
        "policy_noise": np.array([0.9, 0.6]),
        "wall_time_s": np.array([360.0, 720.0]),
    }
    rest = {
        "frames": np.array([50.0, 100.0, 150.0]),
        "stage": np.array(["alpha", "alpha", "beta"], dtype=object),
        "episode_return": np.array([3.0, 4.0, 5.0]),
        "policy_loss": np.array([0.2, 0.2, 0.2]),
        "policy_noise": np.array([0.62, 0.5, 0.45]),
        "wall_time_s": np.array([180.0, 360.0, 1080.0]),
    }
    log = plots.chain_training_logs([warm, rest])
    assert log["frames"].tolist() == [100, 200, 250, 300, 350]
    assert log["wall_time_s"].tolist() == [360, 720, 900, 1080, 1800]
    rows = plots.stage_summary(log)
    assert [(r["stage"], r["frames"]) for r in rows] == [("warmup", 200), ("alpha", 100), ("beta", 50)]
    assert [r["hours"] for r in rows] == pytest.approx([0.2, 0.1, 0.2])
    assert [r["final_noise"] for r in rows] == pytest.approx([0.6, 0.5, 0.45])


def test_chained_fig5_from_two_run_directories(tmp_path):
    for name, stages in (("warm", ("warmup", "warmup")), ("rest", ("alpha", "beta"))):
        (tmp_path / name).mkdir()
        _write_wide_log(tmp_path / name / "train_log.csv", stages)
    path = plots.plot_training(
        [str(tmp_path / "warm"), str(tmp_path / "rest")],
        str(tmp_path / "fig5.png"),
        width=600,
        height=600,
        dpi=100,
        chain=True,
    )
    assert mpimg.imread(path).shape[:2] == (600, 600)


def test_training_log_torchrl_csvlogger_layout(tmp_path):
    scalars = tmp_path / "run2" / "exp" / "scalars"
    scalars.mkdir(parents=True)
    for name, values in (("episode_return", [1.0, 2.0, 3.0]), ("policy_noise", [0.9, 0.8, 0.7])):
        (scalars / f"{name}.csv").write_text("".join(f"{(i + 1) * 100},{v}\n" for i, v in enumerate(values)))
    log = plots.read_training_log(str(tmp_path / "run2"))
    assert log["frames"].tolist() == [100, 200, 300]
    assert log["episode_return"].tolist() == [1.0, 2.0, 3.0]
    assert all(math.isnan(x) for x in log["policy_loss"])


def test_missing_training_log_names_the_expected_layouts(tmp_path):
    with pytest.raises(FileNotFoundError, match="frames.*episode_return"):
        plots.read_training_log(str(tmp_path))


def test_noise_trend_is_the_least_squares_slope_per_million_frames():
    # noise 1.0 - 0.03 per row, rows 6,400 frames apart: -0.03 / 6400 * 1e6 = -4.6875 per 1M.
    frames = (np.arange(20) + 1) * 6400.0
    log = {"frames": frames, "policy_noise": 1.0 - 0.03 * np.arange(20)}
    trend = plots.noise_trend(log)
    assert trend["slope_per_million"] == pytest.approx(-0.03 / 6400 * 1e6)
    assert trend["first"] == pytest.approx(1.0) and trend["last"] == pytest.approx(1.0 - 0.57)
    assert trend["frames"] == pytest.approx(19 * 6400)
    # A rising noise has a positive slope; missing values are skipped, not counted as 0.
    rising = {"frames": np.array([0.0, 1e6, 2e6, 3e6]), "policy_noise": np.array([0.5, np.nan, 0.6, 0.65])}
    assert plots.noise_trend(rising)["slope_per_million"] == pytest.approx(
        np.polyfit([0.0, 2.0, 3.0], [0.5, 0.6, 0.65], 1)[0]
    )
    assert math.isnan(
        plots.noise_trend({"frames": np.array([1.0]), "policy_noise": np.array([0.3])})["slope_per_million"]
    )


def test_cli_labels_runs_and_prints_their_noise_trends(tmp_path, capsys):
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        _write_wide_log(tmp_path / name / "train_log.csv")
    out = tmp_path / "ab.png"
    plots.main(
        [
            str(tmp_path / "a"),
            str(tmp_path / "b"),
            "--out",
            str(out),
            "--labels",
            "ent 0.01",
            "ent 0.001",
            "--width",
            "600",
            "--height",
            "600",
        ]
    )
    text = capsys.readouterr().out
    assert out.exists() and "| ent 0.01 | 121,600 | 1.000 -> 0.430 | -4.688 |" in text
    with pytest.raises(SystemExit):
        plots.main([str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(out), "--labels", "only one"])


def test_cli_max_frames_compares_runs_over_one_budget(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    _write_wide_log(tmp_path / "a" / "train_log.csv")
    plots.main(
        [
            str(tmp_path / "a"),
            "--out",
            str(tmp_path / "a.png"),
            "--max-frames",
            "64000",
            "--width",
            "600",
            "--height",
            "600",
        ]
    )
    # rows 1..10 (frames 6,400..64,000): noise 1.0 -> 0.73, slope -4.688 per 1M as before.
    assert "| " + str(tmp_path / "a") + " | 57,600 | 1.000 -> 0.730 | -4.688 |" in capsys.readouterr().out
