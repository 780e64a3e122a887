"""The fault catalogue of issue 14: each test reproduces one failure a user met (interrupts at
every phase of training, a kill -9 during a checkpoint write, corrupted and crafted files,
conflicting resumes, unseeded workers, batch-dependent evaluation, runaway physics, the
command line's rough edges) and pins the behaviour that replaced it.

Training runs are the tiny ones of tests/train (16 frames per iteration, ~1 s each); the
command-line tests run real processes and signal them as a terminal or a scheduler would.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from _train_util import FRAMES_PER_ITER, TINY, load_ckpt, read_log, tiny_cfg
from sparsevis.checkpoint import IntegrityError, load_checked
from sparsevis.policy import load_policy
from sparsevis.training.loop import train

REPO = Path(__file__).resolve().parents[2]
TIMING = ("fps", "real_time_factor", "collect_s", "update_s", "wall_time_s")


def _rows(run_dir) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in read_log(run_dir)[1]]


def _iterations(run_dir) -> list[int]:
    return [int(r["iteration"]) for r in read_log(run_dir)[1]]


# --------------------------------------------------------------------------- interrupts
def _signal_self(sig):
    os.kill(os.getpid(), sig)


def _at_setup(mp, sig):
    import sparsevis.training.loop as t

    real = t.make_learner
    mp.setattr(t, "make_learner", lambda *a, **k: (_signal_self(sig), real(*a, **k))[1])


def _at_collection(mp, sig):
    """The signal arrives while the collector is gathering the second batch."""
    import sparsevis.training.loop as t

    real = t.make_collector

    def make(*a, **k):
        collector = real(*a, **k)

        class Signalling:
            def __iter__(self):
                for n, batch in enumerate(collector):
                    if n == 1:
                        _signal_self(sig)
                    yield batch

            def __getattr__(self, name):
                return getattr(collector, name)

        return Signalling()

    mp.setattr(t, "make_collector", make)


def _at_update(mp, sig):
    import sparsevis.training.loop as t

    real, calls = t.ppo_update, []

    def update(*a, **k):
        calls.append(1)
        if len(calls) == 2:
            _signal_self(sig)  # mid-update: the update still runs to its end
        return real(*a, **k)

    mp.setattr(t, "ppo_update", update)


def _at_checkpoint(mp, sig):
    import sparsevis.training.loop as t

    real, calls = t.save_checked, []

    def save(obj, path):
        calls.append(1)
        if len(calls) == 1:
            _signal_self(sig)
        real(obj, path)

    mp.setattr(t, "save_checked", save)


def _at_log(mp, sig):
    import sparsevis.training.train_log as t

    real = t.CSVLog.write

    def write(self, row):
        if row["iteration"] == 2:
            _signal_self(sig)
        real(self, row)

    mp.setattr(t.CSVLog, "write", write)


# phase -> (installer, iterations done when it stops, checkpoint_every)
PHASES = {
    "setup": (_at_setup, 0, 100),
    "collection": (_at_collection, 2, 100),
    "update": (_at_update, 2, 100),
    "checkpoint write": (_at_checkpoint, 1, 1),
    "log write": (_at_log, 2, 100),
}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("phase", list(PHASES))
def test_an_interrupt_at_any_phase_stops_after_the_iteration_with_a_checkpoint(phase, sig, tmp_path):
    """Before: SIGINT raised KeyboardInterrupt out of train() (no checkpoint), SIGTERM killed
    the process. Now the iteration in flight finishes, last.pt holds it, and resume= goes on
    with no frame lost. (checkpoint_every=100: no periodic checkpoint helps.)"""
    install, done, every = PHASES[phase]
    run_dir = tmp_path / "run"
    before = signal.getsignal(sig)  # whatever the process had (an earlier test's library may set one)
    with pytest.MonkeyPatch.context() as mp:
        install(mp, sig)
        counters = train(tiny_cfg(f"checkpoint_every={every}", f"total_frames={10 * FRAMES_PER_ITER}"), run_dir)
    assert counters["stopped_by"] == sig.name
    assert counters["iteration"] == done
    assert signal.getsignal(sig) is before  # the handler train() found is restored
    ckpt = load_ckpt(run_dir / "checkpoints" / "last.pt")
    assert ckpt["counters"]["iteration"] == done and ckpt["counters"]["frames"] == done * FRAMES_PER_ITER
    assert _iterations(run_dir) == list(range(1, done + 1))
    assert not [p for p in run_dir.rglob("*") if ".tmp-" in p.name]
    counters = train(tiny_cfg(f"total_frames={(done + 1) * FRAMES_PER_ITER}", f"resume={run_dir}"), run_dir)
    assert "stopped_by" not in counters
    assert _iterations(run_dir) == list(range(1, done + 2))
    assert [int(r["frames"]) for r in read_log(run_dir)[1]] == [FRAMES_PER_ITER * k for k in range(1, done + 2)]


def _cli(*args, **kw) -> subprocess.Popen:
    env = {**os.environ, "HYDRA_FULL_ERROR": "0", **kw.pop("env", {})}
    return subprocess.Popen(
        [sys.executable, "-m", "sparsevis.train", *args],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        **kw,
    )


def _wait_for_rows(proc, run_dir, n, timeout=240):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if proc.poll() is not None:
            raise AssertionError(f"training ended early: {proc.communicate()[1][-3000:]}")
        log = run_dir / "train_log.csv"
        if log.exists() and len(log.read_text().splitlines()) > n:
            return
        time.sleep(0.2)
    raise AssertionError("no training progress")


@pytest.mark.parametrize(
    "sig,status,workers",
    [(signal.SIGINT, 130, 2), (signal.SIGTERM, 143, 2), (signal.SIGTERM, 143, 1)],
    ids=["ctrl-c-to-the-group-2-workers", "sigterm-to-the-group-2-workers", "sigterm-1-worker"],
)
def test_the_command_line_stops_with_one_line_and_the_shell_status(sig, status, workers, tmp_path):
    """Before: a 40-line KeyboardInterrupt traceback and no checkpoint. Now: exit 130 / 143, one
    line naming the resume command, no traceback, a checkpoint, no multiprocessing temp dirs.
    The signal goes to the whole process group (as Ctrl-C in a terminal, or a scheduler's
    SIGTERM, does), workers included: SIGTERM kills them, the learner still checkpoints."""
    run_dir, tmp = tmp_path / "run", tmp_path / "tmp"
    tmp.mkdir()
    cfg = [a for a in TINY if not a.startswith(("collector.workers", "env.num_envs"))]
    proc = _cli(
        *cfg,
        f"collector.workers={workers}",
        "env.num_envs=4",
        "checkpoint_every=1000",
        "total_frames=100000000",
        "max_hours=0.25",  # a run whose test died before signalling it ends by itself
        f"run_dir={run_dir}",
        env={"TMPDIR": str(tmp)},
    )
    _wait_for_rows(proc, run_dir, 2)
    os.killpg(proc.pid, sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err[-3000:]
    assert "Traceback" not in err, err[-3000:]
    lines = [line for line in err.splitlines() if line.startswith("stopped at")]
    assert lines == [
        f"stopped at {load_ckpt(run_dir / 'checkpoints' / 'last.pt')['counters']['frames']} frames; "
        f"continue with: python -m sparsevis.train resume={run_dir}"
    ]
    assert len(read_log(run_dir)[1]) == load_ckpt(run_dir / "checkpoints" / "last.pt")["counters"]["iteration"]
    assert not list(tmp.glob("pymp-*"))


@pytest.mark.parametrize(
    "entry,after_s",
    [("sparsevis.train", 1.5), ("sparsevis.evaluate", 1.5), ("sparsevis.evaluate", 8.0)],
    ids=["train-importing", "evaluate-importing", "evaluate-evaluating"],
)
def test_an_interrupt_during_start_up_is_one_line_and_the_shell_status(entry, after_s, tmp_path):
    """Before: SIGINT or SIGTERM during start-up (imports, Hydra, the checks) printed the
    traceback of whatever was loading. Now: one line naming the signal, exit 143, and no run
    directory left behind. (SIGTERM: a background job's SIGINT may be ignored; the handler
    is the same. After 1.5 s the handler is in place, ~0.4 s after the start here, and a
    tiny training has not started: ~10 s here.)"""
    out = tmp_path / "out"
    args = (
        [f"run_dir={out}", *TINY]
        if entry == "sparsevis.train"
        else ["checkpoint=anymal_b_delta", "study=table3", f"out={out}"]
    )
    proc = subprocess.Popen(
        [sys.executable, "-m", entry, *args],
        cwd=REPO,
        env={**os.environ, "HYDRA_FULL_ERROR": "0"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(after_s)
    if proc.poll() is not None:
        pytest.fail(f"{entry} ended before the signal: {proc.communicate()[1][-2000:]}")
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err[-3000:]
    assert "Traceback" not in err, err[-3000:]
    assert f"{entry}: interrupted by SIGTERM" in err.strip().splitlines()[-1]
    if entry == "sparsevis.train":
        assert not out.exists() or not (out / "train_log.csv").exists()


def test_kill_9_during_a_checkpoint_write_keeps_the_old_checkpoint_and_the_temp_file_is_cleaned(tmp_path):
    """Before: a 0-byte .last.pt.tmp-PID stayed for good. Now the old last.pt is intact (the
    write is atomic) and the next start removes the dead process's temporary file."""
    run_dir = tmp_path / "run"
    train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), run_dir)
    last = run_dir / "checkpoints" / "last.pt"
    before = last.read_bytes()
    script = (
        "import os, signal, torch\n"
        "from sparsevis.checkpoint import save_checked, load_checked\n"
        "real = torch.save\n"
        "def dying(obj, f, *a, **k):\n"
        "    f.write(b'PK partial')\n    f.flush()\n    os.kill(os.getpid(), signal.SIGKILL)\n"
        "torch.save = dying\n"
        f"save_checked(load_checked({str(last)!r}), {str(last)!r})\n"
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL
    stale = list(last.parent.glob(".last.pt.tmp-*"))
    assert len(stale) == 1
    assert last.read_bytes() == before and load_checked(last)["counters"]["iteration"] == 1
    train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}", f"resume={run_dir}"), run_dir)
    assert not stale[0].exists()
    assert _iterations(run_dir) == [1, 2]


# --------------------------------------------------------------------------- run directories
def _killed_before_its_first_checkpoint(run_dir):
    """What a run killed (kill -9, a crash) before its first checkpoint leaves."""
    train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}"), run_dir)
    shutil.rmtree(run_dir / "checkpoints")


def test_a_run_without_a_checkpoint_resumes_from_its_config(tmp_path, capture_updates):
    """Before: resume= said it held no checkpoint, a fresh start that it held a run. Now resume=
    starts it over from its saved config (the log's orphan rows dropped)."""
    run_dir = tmp_path / "run"
    _killed_before_its_first_checkpoint(run_dir)
    first = _rows(run_dir)
    capture_updates.clear()
    train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}", f"resume={run_dir}"), run_dir)
    assert _rows(run_dir) == first  # the same seed: the same two iterations again, once each
    assert len(capture_updates) == 2


def test_a_run_is_replaced_only_with_overwrite_true(tmp_path):
    run_dir = tmp_path / "run"
    _killed_before_its_first_checkpoint(run_dir)
    (run_dir / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="resume=.*overwrite=true"):
        train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), run_dir)
    train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}", "overwrite=true", "seed=1"), run_dir)
    assert _iterations(run_dir) == [1]
    assert load_ckpt(run_dir / "checkpoints" / "last.pt")["config"]["seed"] == 1
    assert (run_dir / "notes.txt").read_text() == "mine"  # only the run's own files were replaced
    with pytest.raises(ValueError, match="overwrite=true replaces a run and resume= continues one"):
        train(tiny_cfg("overwrite=true", f"resume={run_dir}"), run_dir)


# --------------------------------------------------------------------------- reproducibility
def test_two_runs_with_two_workers_and_one_seed_log_the_same_rows(tmp_path):
    """Before: three runs, three different first rows (returns nan / -111.7 / -128.7): the worker
    processes' RNGs were not seeded. Now each worker seeds from seed and its index."""
    cfg = ("env.num_envs=4", "collector.workers=2", f"total_frames={4 * FRAMES_PER_ITER}")
    train(tiny_cfg(*cfg), tmp_path / "a")
    train(tiny_cfg(*cfg), tmp_path / "b")
    rows = _rows(tmp_path / "a")
    assert len(rows) == 2 and rows == _rows(tmp_path / "b")
    train(tiny_cfg(*cfg, "seed=1"), tmp_path / "c")
    assert _rows(tmp_path / "c") != rows


def test_resume_restores_every_generator(tmp_path, copy_run, monkeypatch):
    """last.pt holds the learner's torch / numpy / python states (tensors and plain values,
    weights-only loadable) and resume restores them; the workers' generators are seeded from
    seed and the iteration, so resuming one checkpoint twice gives the same run."""
    import sparsevis.training.loop as t
    from sparsevis.seeding import rng_state

    run_dir = tmp_path / "run"
    train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), run_dir)
    saved = load_ckpt(run_dir / "checkpoints" / "last.pt")["rng"]
    restored, real = [], t.set_rng_state
    monkeypatch.setattr(t, "set_rng_state", lambda s: (real(s), restored.append(rng_state())))
    a, b = copy_run(run_dir), tmp_path / "b"
    shutil.copytree(run_dir, b)
    for d in (a, b):
        train(tiny_cfg(f"total_frames={3 * FRAMES_PER_ITER}", f"resume={d}"), d)
    assert _rows(a) == _rows(b) and len(_rows(a)) == 3
    assert len(restored) == 2
    for now in restored:
        assert torch.equal(now["torch"], saved["torch"])
        assert (
            torch.equal(now["numpy"]["keys"], saved["numpy"]["keys"]) and now["numpy"]["pos"] == saved["numpy"]["pos"]
        )
        assert list(now["python"][1]) == list(saved["python"][1])


# --------------------------------------------------------------------------- resume refusals
def test_resume_refuses_conflicting_overrides_naming_each_key(tmp_path):
    """Before: exit 0, the saved config silently used. Now refused before anything is written."""
    from sparsevis.run_config import ResumeConflict

    run_dir = tmp_path / "run"
    train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), run_dir)
    listing = sorted(p.name for p in run_dir.rglob("*"))
    with pytest.raises(ResumeConflict) as err:
        train(
            tiny_cfg(
                f"resume={run_dir}", "algo.lr=1e-3", "env.num_envs=8", "env.reward.c_v=2.0", "seed=5", "policy=blind"
            ),
            run_dir,
        )
    msg = str(err.value)
    for key in ("algo.lr", "env.num_envs", "env.reward.c_v", "seed", "policy.obs_keys"):
        assert key in msg
    assert (
        "may change only: resume, total_frames, max_hours, checkpoint_every, snapshot_every, progress, device, collector, logger"
        in msg
    )
    assert sorted(p.name for p in run_dir.rglob("*")) == listing


def test_resume_compares_only_the_keys_the_command_line_names(tmp_path):
    """From the command line, a default changed in conf/ since the run started is no conflict."""
    from sparsevis.run_config import resume_conflicts

    saved = {"algo": {"lr": 3e-4, "gamma": 0.99}, "seed": 0, "total_frames": 10}
    new = {"algo": {"lr": 3e-4, "gamma": 0.98}, "seed": 0, "total_frames": 20}
    assert resume_conflicts(saved, new, ["total_frames=20"]) == []
    assert resume_conflicts(saved, new, ["algo.gamma=0.98", "total_frames=20"]) == ["algo.gamma"]
    assert resume_conflicts(saved, new) == ["algo.gamma"]


def test_a_resume_takes_the_checkpointing_it_is_given(tmp_path, monkeypatch):
    """checkpoint_every given on a resume is the one the resumed run checkpoints with."""
    import sparsevis.training.loop as t

    run_dir = tmp_path / "run"
    train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), run_dir)
    saved, real = [], t.save_checked
    monkeypatch.setattr(
        t, "save_checked", lambda obj, path: (saved.append(obj["counters"]["iteration"]), real(obj, path))
    )
    train(tiny_cfg(f"total_frames={4 * FRAMES_PER_ITER}", "checkpoint_every=1", f"resume={run_dir}"), run_dir)
    assert saved[:3] == [2, 3, 4]


def test_a_resume_keeps_the_runs_recording_settings_unless_the_command_line_names_them(tmp_path):
    """Before: ``resume=DIR`` alone took train.yaml's defaults for every RESUME_SETTINGS key,
    so a run's snapshot_every=50 became null (no more snapshots) and its checkpoint_every 20."""
    from omegaconf import OmegaConf

    from sparsevis.training.run_dir import resumed_config

    run_dir = tmp_path / "run"
    run_dir.mkdir()
    saved = {"seed": 0, "snapshot_every": 50, "checkpoint_every": 10, "progress": False, "total_frames": 8}
    OmegaConf.save(OmegaConf.create(saved), run_dir / "config.yaml")
    new = {"seed": 0, "snapshot_every": None, "checkpoint_every": 20, "progress": True, "total_frames": None}
    kept = resumed_config(run_dir, {**new, "resume": str(run_dir)}, [f"resume={run_dir}"])
    assert (kept["snapshot_every"], kept["checkpoint_every"], kept["progress"]) == (50, 10, False)
    assert kept["total_frames"] is None  # the budget is the command line's: resume=DIR alone continues
    named = resumed_config(run_dir, {**new, "snapshot_every": 5}, [f"resume={run_dir}", "snapshot_every=5"])
    assert (named["snapshot_every"], named["checkpoint_every"]) == (5, 10)


def test_training_refuses_env_task_overrides_it_would_ignore(tmp_path, no_env):
    """Before: env.task.terrain=stairs trained on the curriculum's terrains without a word."""
    with pytest.raises(ValueError, match=r"env\.task\.terrain set, but training never reads env\.task"):
        train(tiny_cfg("env.task.terrain=stairs"), tmp_path / "run")
    assert not (tmp_path / "run").exists()


# --------------------------------------------------------------------------- files
def _flip_inside_a_tensor(path: Path, tensor: torch.Tensor, n: int = 4096) -> None:
    raw = bytearray(path.read_bytes())
    at = raw.find(tensor.numpy().tobytes()[:64])
    assert at > 0
    for i in range(at, min(at + n, len(raw))):
        raw[i] ^= 0x5A
    path.write_bytes(bytes(raw))


@pytest.mark.parametrize("name", ["policy.pt", "last.pt"])
def test_corrupted_files_are_refused_naming_them(name, tmp_path):
    """Before: 4 kB of flipped bytes inside a policy.pt loaded silently (weights up to 1.6e7)."""
    if name == "policy.pt":
        path = tmp_path / "policy.pt"
        shutil.copy(REPO / "policies" / "anymal_b_delta" / "policy.pt", path)
        weight = load_checked(path)["actor"]
    else:
        run_dir = tmp_path / "run"
        train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), run_dir)
        path = run_dir / "checkpoints" / "last.pt"
        weight = load_checked(path)["policy"]["actor"]
    big = max(weight.values(), key=lambda t: t.numel())
    _flip_inside_a_tensor(path, big)
    with pytest.raises(IntegrityError, match=rf"{path.name}.* is corrupted"):
        load_policy(path)
    if name == "last.pt":
        with pytest.raises(IntegrityError, match="corrupted"):
            train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}", f"resume={tmp_path / 'run'}"), tmp_path / "run")


class _Exploit:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_a_crafted_file_that_would_run_code_is_refused(tmp_path):
    """Before: load_policy used torch.load(weights_only=False): unpickling ran the file's code."""
    marker = tmp_path / "pwned"
    payload = load_checked(REPO / "policies" / "anymal_b_delta" / "policy.pt")
    payload["meta"] = {**payload["meta"], "x": _Exploit(marker)}
    torch.save(payload, tmp_path / "policy.pt")
    with pytest.raises(IntegrityError, match="weights-only"):
        load_policy(tmp_path / "policy.pt")
    assert not marker.exists()


def test_shipped_policies_carry_a_checksum():
    for path in sorted((REPO / "policies").glob("*/policy.pt")):
        assert "checksum" in load_checked(path), path


# --------------------------------------------------------------------------- physics
@pytest.mark.parametrize("what,value", [("qvel", 1e6), ("qpos_x", 60.0), ("qpos_z", 25.0)])
def test_runaway_physics_ends_the_episode_as_diverged(what, value):
    """Before: a qvel of 1e6 (below MuJoCo's 1e10 threshold) was neither diverged nor
    terminated, and the base flew to ~1e4 m at -8e12 reward per step."""
    from sparsevis.envs import make_env

    env = make_env(num_envs=2, terrain="flat")
    td = env.reset()
    d = env.composer_envs[0].physics.data
    if what == "qvel":
        d.qvel[0] = value
    else:
        d.qpos[0 if what == "qpos_x" else 2] = value
    td = env.step(td.set("action", torch.zeros(2, 12)))["next"]
    assert td["diverged"].ravel().tolist() == [True, False]
    assert td["terminated"].ravel().tolist() == [True, False]
    assert td["reward"][0].item() == 0.0 and torch.isfinite(td["reward"]).all()
    env.close()


# --------------------------------------------------------------------------- evaluation
def _evaluate(out, *overrides):
    from sparsevis.evaluation.plan import compose_evaluate
    from sparsevis.evaluation.runner import evaluate

    overrides = [*overrides, "plots=false", "save_trajectories=false", f"out={out}"]
    cfg, choices = compose_evaluate(overrides)
    return evaluate(cfg, choices, overrides=overrides, log=lambda _m: None)


def test_evaluation_does_not_depend_on_its_batching(tmp_path):
    """Before: with sensor noise, 4 of 4 falls with the default batch_envs, 2 of 4 time-outs with
    batch_envs=2: the noise was drawn for the whole batch from one stream."""
    base = (
        "checkpoint=anymal_b_delta",
        "scenario=stairs_v06",
        "noise_std=0.03",
        "repetitions=3",
        "episode_length_s=1.0",
    )
    files = []
    for batch in (3, 2, 1):
        _evaluate(tmp_path / f"b{batch}", *base, f"batch_envs={batch}")
        files.append((tmp_path / f"b{batch}" / "scenarios" / "stairs_v06" / "episodes.csv").read_bytes())
    assert files[0] == files[1] == files[2]


def test_a_negative_seed_is_refused_before_anything_is_written(tmp_path):
    """Before: seed=-1 crashed mid-evaluation and left a partial out/ that blocked the rerun."""
    from sparsevis.evaluation.scenarios import EvaluationError

    with pytest.raises(EvaluationError, match=r"seed=-1 must be an integer"):
        _evaluate(tmp_path / "out", "policy=scripted", "scenario=flat_vx05", "seed=-1")
    assert not (tmp_path / "out").exists()
    with pytest.raises(ValueError, match=r"seed=-1 must be an integer"):
        train(tiny_cfg("seed=-1"), tmp_path / "run")


def test_evaluation_writes_by_default_where_git_does_not_look():
    """Before: results/eval/ inside the repository, which git status then showed."""
    from sparsevis.evaluation.plan import default_out
    from sparsevis.evaluation.scenarios import load_study

    out = default_out("anymal_b_delta", load_study("table3"))
    ignored = subprocess.run(["git", "check-ignore", "-q", os.path.join(out, "table.md")], cwd=REPO)
    assert ignored.returncode == 0, out


# --------------------------------------------------------------------------- command line
def _run_cli(module, *args, timeout=180):
    env = {**os.environ, "HYDRA_FULL_ERROR": "0", "MUJOCO_GL": "egl"}
    return subprocess.run(
        [sys.executable, "-m", module, *args], cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout
    )


def test_a_refused_training_config_prints_one_line_and_leaves_no_directory(tmp_path):
    """Before: a Hydra traceback, and Hydra's empty run directory stayed."""
    run_dir = tmp_path / "run"
    proc = _run_cli("sparsevis.train", "algo.lr=-1", f"run_dir={run_dir}")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "sparsevis.train: error: algo.lr=-1.0 must be > 0"
    ]  # a float key (the schema)
    assert not run_dir.exists()


@pytest.mark.parametrize(
    "module,keys",
    [
        ("sparsevis.train", ("run_dir=", "resume=", "total_frames=", "max_hours=")),
        ("sparsevis.evaluate", ("checkpoint=", "study=", "scenario=")),
    ],
)
def test_help_starts_with_a_short_usage(module, keys):
    """Before: --help dumped 411 lines of config and no usage."""
    proc = _run_cli(module, "--help", timeout=120)
    assert proc.returncode == 0
    head = "\n".join(proc.stdout.splitlines()[:15])
    assert head.startswith(f"usage: python -m {module}")
    for key in keys:
        assert key in head


def test_the_readme_example_returns_the_steps_its_comment_says():
    """Before: env.rollout(100) returned 58 steps (it stops when any robot is done)."""
    readme = (REPO / "README.md").read_text()
    start = readme.index("from sparsevis.envs import make_env")
    code = readme[start : readme.index("```", start)]
    scope: dict = {}
    exec(code.replace("num_envs=16", "num_envs=4"), scope)  # fewer robots, the same call
    assert tuple(scope["td"]["rays"].shape) == (4, 100, 11)
    assert float(scope["td"]["rays"].min()) >= 0.1 and float(scope["td"]["rays"].max()) <= 8.0
