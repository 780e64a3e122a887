"""Sweeps through Hydra's launcher plugins (``conf/hydra/launcher/``): two jobs through
joblib (``cores``) and through submitit's local executor (``slurm_local``), and the SLURM
launcher's config composing with hydra-core 1.3 (no cluster here to run it)."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sparsevis.config import config_dir

from _extras import need

HERE = Path(__file__).parent
RECORD = "+hydra.callbacks.record._target_=_record_job.RecordJob"
EVAL_TINY = [
    "policy=scripted",
    "scenario=flat_vx05",
    "repetitions=1",
    "episode_length_s=0.2",
    "batch_envs=1",
    "plots=false",
    "save_trajectories=false",
]
TRAIN_TINY = [
    "env.num_envs=2",
    "algo.rollout_steps=8",
    "algo.minibatches=2",
    "collector.workers=1",
    "progress=false",
    "env.episode_length_s=0.05",
    "total_frames=16",
]


def sweep(app: str, launcher: str, sweep_dir: Path, *overrides: str) -> list[dict]:
    """Run ``python -m sparsevis.<app> -m`` through ``launcher``; the jobs' records by job number."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])}
    cmd = [
        sys.executable,
        "-m",
        f"sparsevis.{app}",
        "-m",
        f"hydra/launcher={launcher}",
        RECORD,
        f"hydra.sweep.dir={sweep_dir}",
        "hydra.sweep.subdir=${hydra.job.num}",
        *overrides,
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=sweep_dir.parent, env=env)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    records = sorted((sweep_dir / ".jobs").glob("*.json"), key=lambda p: int(p.stem))
    return [json.loads(p.read_text()) for p in records]


def test_joblib_runs_an_evaluation_sweep_in_pinned_processes_and_gather_collects_it(tmp_path):
    need("hydra_plugins.hydra_joblib_launcher")
    from sparsevis.evaluation.gather import gather

    jobs = sweep("evaluate", "cores", tmp_path / "mr", *EVAL_TINY, "seed=0,1")
    assert len(jobs) == 2
    assert all(j["pid"] != os.getpid() for j in jobs)
    usable = os.sched_getaffinity(0)
    if len(usable) >= 2:  # one core each, never the same one twice at a time
        assert all(len(j["cores"]) == 1 and j["threads"] == 1 for j in jobs)
        if jobs[0]["pid"] != jobs[1]["pid"]:
            assert jobs[0]["cores"] != jobs[1]["cores"]
    rows = gather(str(tmp_path / "mr"))["rows"]
    assert sorted(r["run"] for r in rows) == ["0", "1"]
    assert {r["overrides"].split("seed=")[1].split()[0] for r in rows} == {"0", "1"}


def test_submitit_local_runs_a_training_sweep_of_two_seeds(tmp_path):
    need("hydra_plugins.hydra_submitit_launcher")
    jobs = sweep("train", "slurm_local", tmp_path / "tr", *TRAIN_TINY, "seed=0,1")
    assert len(jobs) == 2 and len({j["pid"] for j in jobs}) == 2  # a process per job
    for k in (0, 1):
        run = tmp_path / "tr" / str(k)
        with open(run / "train_log.csv", newline="") as f:
            assert [r["frames"] for r in csv.DictReader(f)] == ["16"]
        assert (run / "checkpoints" / "last.pt").is_file()
        assert f"seed: {k}" in (run / "config.yaml").read_text()


@pytest.mark.parametrize("app", ["train", "evaluate"])
def test_the_slurm_launcher_composes_with_hydra_1_3(app):
    # hydra-submitit-launcher 1.2.0 has a reported structured-config clash with Hydra 1.3.2
    # (hydra#2697); it composes with the pinned versions, partition override included.
    need("hydra_plugins.hydra_submitit_launcher")
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        cfg = compose(app, ["hydra/launcher=slurm", "hydra.launcher.partition=cpu"], return_hydra_config=True)
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("SlurmLauncher")
    assert (launcher.partition, launcher.cpus_per_task, launcher.timeout_min) == ("cpu", 8, 720)
    with pytest.raises(Exception, match="partition"):  # the plugin's schema still checks keys
        with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
            compose(app, ["hydra/launcher=slurm_local", "hydra.launcher.partition=cpu"], return_hydra_config=True)
