"""A full disk or a damaged config never leaves a broken run: the write that fails
(checkpoint.atomic_save) raises ``WriteError`` naming the file, the error and the free space,
the previous ``last.pt`` stays loadable and ``resume=`` continues once there is room again;
a ``config.yaml`` that does not parse is named on ``resume=``, not a YAML traceback."""

from __future__ import annotations

import errno
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from _train_util import FRAMES_PER_ITER, TINY, load_ckpt, read_log, tiny_cfg
from sparsevis.checkpoint import WriteError, atomic_save
from sparsevis.training.loop import train

REPO = Path(__file__).resolve().parents[2]


def _fail_after(monkeypatch, n_ok: int, err: BaseException):
    """``torch.save`` writes ``n_ok`` files, then writes half a file and raises ``err``."""
    import sparsevis.checkpoint as checkpoint

    real, calls = torch.save, []

    def save(obj, f, *args, **kwargs):
        calls.append(1)
        if len(calls) > n_ok:
            f.write(b"half a checkpoint")
            raise err
        return real(obj, f, *args, **kwargs)

    monkeypatch.setattr(checkpoint.torch, "save", save)


def test_a_failed_write_keeps_the_previous_file_and_says_why(tmp_path, monkeypatch):
    path = tmp_path / "last.pt"
    atomic_save({"a": 1}, path)
    _fail_after(monkeypatch, 0, OSError(errno.ENOSPC, "No space left on device"))
    with pytest.raises(
        WriteError, match=r"could not write .*last.pt.*No space left on device; .* MB free there"
    ) as err:
        atomic_save({"a": 2}, path)
    assert err.value.errno == errno.ENOSPC
    assert torch.load(path) == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["last.pt"]  # no temporary left


def test_torchs_short_write_on_a_full_disk_is_named_as_such(tmp_path, monkeypatch):
    import sparsevis.checkpoint as checkpoint

    _fail_after(monkeypatch, 0, RuntimeError("[enforce fail at inline_container.cc:672] . unexpected pos 1 vs 2"))
    monkeypatch.setattr(shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(10**9, 10**9, 0))
    with pytest.raises(WriteError, match="No space left on device \\(torch: .*unexpected pos") as err:
        checkpoint.atomic_save({"a": 1}, tmp_path / "x.pt")
    assert err.value.errno == errno.ENOSPC


def test_other_errors_pass_through(tmp_path, monkeypatch):
    _fail_after(monkeypatch, 0, RuntimeError("cannot pickle 'generator' object"))
    with pytest.raises(RuntimeError, match="cannot pickle"):
        atomic_save({"a": 1}, tmp_path / "x.pt")


def test_a_run_that_hits_a_full_disk_resumes_from_its_last_checkpoint(tmp_path, monkeypatch):
    run_dir = tmp_path / "run"
    cfg = tiny_cfg(f"total_frames={3 * FRAMES_PER_ITER}", "checkpoint_every=1")
    with monkeypatch.context() as mp:
        _fail_after(mp, 1, OSError(errno.ENOSPC, "No space left on device"))  # iteration 2's last.pt fails
        with pytest.raises(WriteError, match="last.pt"):
            train(cfg, run_dir)
    assert load_ckpt(run_dir / "checkpoints" / "last.pt")["counters"]["iteration"] == 1
    train(tiny_cfg(f"total_frames={3 * FRAMES_PER_ITER}", "checkpoint_every=1", f"resume={run_dir}"), run_dir)
    _, rows = read_log(run_dir)
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3]


def _can_mount_tmpfs(where: Path) -> bool:
    where.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2000k", "tmpfs", str(where)], capture_output=True)
    return done.returncode == 0


def test_on_a_real_full_filesystem_the_command_line_stops_with_one_line(tmp_path):
    small = tmp_path / "small"
    if not _can_mount_tmpfs(small):
        pytest.skip("mounting a small tmpfs needs privileges this machine does not give")
    try:
        run = small / "run"
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "sparsevis.train",
                *TINY,
                "total_frames=160",
                "checkpoint_every=1",
                f"run_dir={run}",
            ],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 1
        errors = [line for line in done.stderr.splitlines() if line.startswith("sparsevis.train: error:")]
        assert len(errors) == 1 and "No space left on device" in errors[0] and str(run) in errors[0]
        assert load_ckpt(run / "checkpoints" / "last.pt")["counters"]["iteration"] >= 1
    finally:
        subprocess.run(["umount", str(small)], capture_output=True)


@pytest.mark.parametrize("text", ["env: [unclosed\n", "- a list\n"])
def test_a_damaged_config_yaml_is_named_on_resume(tmp_path, no_env, text):
    run_dir = tmp_path / "run"
    (run_dir / "checkpoints").mkdir(parents=True)
    (run_dir / "config.yaml").write_text(text)
    with pytest.raises(ValueError, match=r"resume=.*run'?: its config.yaml (is not readable|holds list)"):
        train(tiny_cfg(f"resume={run_dir}"), run_dir)
    assert (run_dir / "config.yaml").read_text() == text  # left as it was
