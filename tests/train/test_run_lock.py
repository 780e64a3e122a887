"""One writer per run directory (sparsevis/run_lock.py), with real processes: a second
training on a directory in use stops before any work, naming the holder's pid; a holder
killed with SIGKILL leaves no lock behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from _train_util import FRAMES_PER_ITER, TINY, log_lines, tiny_cfg
from sparsevis.training.loop import train
from sparsevis.run_lock import RunDirBusy

REPO = Path(__file__).resolve().parents[2]
HOLD = (
    "import sys, time; from sparsevis.run_lock import RunDirLock; "
    "lock = RunDirLock(sys.argv[1]).acquire(); print('held', flush=True); time.sleep(120)"
)


@pytest.fixture
def holder(tmp_path):
    """A process holding ``tmp_path / 'run'``'s lock: (run_dir, process)."""
    run_dir = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(run_dir)], stdout=subprocess.PIPE, text=True, cwd=REPO)
    assert proc.stdout.readline().strip() == "held"
    yield run_dir, proc
    proc.kill()
    proc.wait()


def test_a_second_writer_is_refused_naming_the_holder_and_writes_nothing(holder, no_env):
    run_dir, proc = holder
    with pytest.raises(RunDirBusy, match=rf"in use by pid {proc.pid} on "):
        train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), run_dir)
    assert sorted(p.name for p in run_dir.iterdir()) == [".lock"]  # no config, log or checkpoint


def test_a_killed_holder_leaves_no_lock(holder):
    run_dir, proc = holder
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), run_dir)
    assert len(log_lines(run_dir)) == 2  # header and one iteration


def test_the_command_line_exits_with_one_line_while_a_run_holds_it(holder):
    run_dir, proc = holder
    train_dir = run_dir  # the holder's directory, resumed by a second command
    done = subprocess.run(
        [sys.executable, "-m", "sparsevis.train", *TINY, f"run_dir={train_dir}", f"total_frames={FRAMES_PER_ITER}"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2
    errors = [line for line in done.stderr.splitlines() if line.startswith("sparsevis.train: error:")]
    assert len(errors) == 1 and f"pid {proc.pid}" in errors[0], done.stderr
    assert not (run_dir / "train_log.csv").exists()
