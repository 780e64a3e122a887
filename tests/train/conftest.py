"""Fixtures of the training tests (helpers: ``_train_util.py``).

Runs shared by several tests are made once (session/module scope) and only read; a test
that must write into a run copies it first (``copy_run``).
"""

from __future__ import annotations

import copy

import pytest
import torch

from _train_util import FRAMES_PER_ITER, STAGE_SWITCH, load_ckpt, obs_keys, tiny_cfg


def install_capture(monkeypatch) -> list[dict]:
    """Wrap ``sparsevis.training.loop.ppo_update``. Each call appends a record: before the update,
    the actor's and the optimiser's state, the batch, torch's thread count, and the ``loc`` the current actor gives
    on the batch's observations; after it, the actor's log-std parameter and the losses."""
    import sparsevis.training.loop as train_mod
    from sparsevis.policy import action_std_parameter

    records: list[dict] = []
    real = train_mod.ppo_update

    def wrapped(batch, loss, gae, optim, algo, min_std, actor, **kwargs):
        rec = {
            "actor": copy.deepcopy(actor.state_dict()),
            "optim": copy.deepcopy(optim.state_dict()),
            "batch": batch.clone(),
            "threads": torch.get_num_threads(),
        }
        with torch.no_grad():
            rec["loc_now"] = actor(batch.select(*obs_keys(actor)).clone())["loc"]
        out = real(batch, loss, gae, optim, algo, min_std, actor, **kwargs)
        rec["log_std_after"] = action_std_parameter(actor).detach().clone()
        rec["losses"] = out
        records.append(rec)
        return out

    monkeypatch.setattr(train_mod, "ppo_update", wrapped)
    return records


@pytest.fixture
def capture_updates(monkeypatch):
    return install_capture(monkeypatch)


@pytest.fixture
def no_env(monkeypatch):
    """Make building any training env or collector fail loudly (for checks that must come first)."""
    import sparsevis.training.factories as factories
    import sparsevis.training.loop as loop

    def boom(*args, **kwargs):
        raise AssertionError("an env/collector was built before the config was rejected")

    monkeypatch.setattr(loop, "make_collector", boom)
    monkeypatch.setattr(factories, "make_train_env", boom)
    monkeypatch.setattr(factories, "make_env", boom)


@pytest.fixture
def copy_run(tmp_path):
    """``copy_run(src) -> a writable copy of the run directory src``."""
    import shutil

    def _copy(src):
        dst = tmp_path / f"copy_{src.name}"
        shutil.copytree(src, dst)
        return dst

    return _copy


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
    """A finished 2-iteration perceptual run: (run_dir, counters, update records)."""
    from sparsevis.training.loop import train

    run_dir = tmp_path_factory.mktemp("smoke") / "run"
    with pytest.MonkeyPatch.context() as mp:
        records = install_capture(mp)
        counters = train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}"), run_dir)
    return run_dir, counters, records


@pytest.fixture(scope="session")
def resumed_run(tmp_path_factory):
    """2 iterations, then resumed to 4: (run_dir, saved last.pt before resuming, log lines
    before resuming, counters returned by the resumed train(), records of the resumed run)."""
    from sparsevis.training.loop import train

    run_dir = tmp_path_factory.mktemp("resume") / "run"
    train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}"), run_dir)
    saved = load_ckpt(run_dir / "checkpoints" / "last.pt")
    lines = (run_dir / "train_log.csv").read_text().splitlines()
    with pytest.MonkeyPatch.context() as mp:
        records = install_capture(mp)
        counters = train(tiny_cfg(f"total_frames={4 * FRAMES_PER_ITER}", f"resume={run_dir}"), run_dir)
    return run_dir, saved, lines, counters, records


@pytest.fixture(scope="session")
def stage_run(tmp_path_factory):
    """min_policy_noise above init_std: warmup and alpha each end after one update.
    (run_dir, counters, records)."""
    from sparsevis.training.loop import train

    run_dir = tmp_path_factory.mktemp("stages") / "run"
    with pytest.MonkeyPatch.context() as mp:
        records = install_capture(mp)
        counters = train(tiny_cfg(*STAGE_SWITCH), run_dir)
    return run_dir, counters, records


@pytest.fixture(scope="session")
def blind_run(tmp_path_factory):
    """A finished 1-iteration blind run (read-only)."""
    from sparsevis.training.loop import train

    run_dir = tmp_path_factory.mktemp("blind") / "run"
    train(tiny_cfg("policy=blind", f"total_frames={FRAMES_PER_ITER}"), run_dir)
    return run_dir
