"""The command line: Hydra app errors, multirun sweeps and gathering them."""

from __future__ import annotations

import csv
import os
import subprocess
import sys

from sparsevis.evaluation import gather, tables

ENV = {**os.environ, "MUJOCO_GL": "egl", "HYDRA_FULL_ERROR": "0"}


def _run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "sparsevis.evaluate", *args],
        cwd=cwd,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_unknown_scenario_names_the_allowed_ones(tmp_path):
    p = _run("policy=scripted", "scenario=stairs_v99", cwd=tmp_path)
    assert p.returncode != 0
    assert "Could not find 'scenario/stairs_v99'" in p.stderr and "stairs_v06" in p.stderr
    assert os.listdir(tmp_path) == []  # Hydra wrote nothing either


def test_missing_checkpoint_exits_2_before_anything_is_written(tmp_path):
    out = tmp_path / "res"
    p = _run(f"checkpoint={tmp_path / 'missing.pt'}", "scenario=stairs_v06", f"out={out}", cwd=tmp_path)
    assert p.returncode == 2
    assert "sparsevis.evaluate: error: checkpoint not found" in p.stderr
    assert not out.exists()


def test_a_noise_sweep_multirun_is_gathered_into_one_table(tmp_path):
    sweep = tmp_path / "mr"
    p = _run(
        "-m",
        "policy=scripted",
        "scenario=flat_vx05",
        "repetitions=1",
        "episode_length_s=1.2",
        "plots=false",
        "save_trajectories=false",
        "transforms.noise.std=0.0,0.03",
        f"out={sweep}",  # the sweep's root: each job below it (issue 31)
        cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr[-2000:]
    jobs = sorted(d for d in os.listdir(sweep) if (sweep / d).is_dir())
    assert [j.split(",")[-1] for j in jobs] == ["transforms.noise.std=0.0", "transforms.noise.std=0.03"]
    assert [j[:2] for j in jobs] == ["0_", "1_"] and not any("out=" in j for j in jobs)
    assert all((sweep / j / "summary.json").exists() for j in jobs)
    noise = [open(sweep / j / "scenarios" / "flat_vx05" / "transforms.yaml").read() for j in jobs]
    assert "std: 0.0\n" in noise[0] and "std: 0.03\n" in noise[1]
    assert gather.main([str(sweep), "--reference", "transforms.noise.std=0.0"]) == 0
    md = (sweep / "gathered.md").read_text()
    assert tables.parse_header(md)[1:] == tables.COLUMNS["table4"][1:]
    body = [line for line in md.splitlines() if line.startswith("| ")][1:]
    assert [line.split(":")[0] for line in body] == ["| transforms.noise.std=0.0", "| transforms.noise.std=0.03"]
    with open(sweep / "gathered.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["scenario"] for r in rows] == ["flat_vx05", "flat_vx05"]
    assert [r["ratio_vx_mean"] for r in rows] == ["1.0", "1.0"]  # standing ignores the rays
