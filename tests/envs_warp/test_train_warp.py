"""Training on the Warp backend (``env.backend=warp``, Warp's CPU device): the collector, GAE,
the PPO update, checkpoints and resume, as on the CPU env; and what it refuses before any work.

The run is tiny (4 worlds x 8 control steps per iteration, 5-step episodes so that episodes
end inside a batch) on stage delta with legged_gym's terrain levels, so that the log's terrain
columns and the levels saved in ``last.pt`` are exercised too."""

from __future__ import annotations

import csv
import math
import re

import pytest
import torch

from _extras import need
from sparsevis.config import compose, to_container, typed_config

FRAMES_PER_ITER = 4 * 8
TINY = (
    "env.backend=warp",
    "env.num_envs=4",
    "algo.rollout_steps=8",
    "algo.minibatches=2",
    "progress=false",
    "env.episode_length_s=0.05",
    "stage=delta",
    "+terrain_levels=legged_gym",
)


def tiny_cfg(*overrides: str) -> dict:
    return to_container(compose("train", [*TINY, *overrides]))


def tiny_settings(*overrides: str):
    return typed_config("train", tiny_cfg(*overrides))


def read_log(run_dir):
    with open(run_dir / "train_log.csv", newline="") as f:
        reader = csv.DictReader(f)
        return list(reader.fieldnames), list(reader)


def capture_updates(monkeypatch) -> list[dict]:
    """Record, at every PPO update, the actor's state before it and the batch."""
    import copy

    import sparsevis.training.loop as loop

    records, real = [], loop.ppo_update

    def wrapped(batch, loss, gae, optim, algo, min_std, actor, **kwargs):
        records.append({"actor": copy.deepcopy(actor.state_dict()), "batch": batch.clone()})
        return real(batch, loss, gae, optim, algo, min_std, actor, **kwargs)

    monkeypatch.setattr(loop, "ppo_update", wrapped)
    return records


@pytest.fixture(scope="module")
def warp_run(tmp_path_factory):
    """2 iterations on the Warp backend, then resumed to 3: (run_dir, last.pt before the
    resume, log rows before it, the resumed counters, the resumed run's update records)."""
    need("mujoco_warp")
    from sparsevis.checkpoint import load_checked
    from sparsevis.training.loop import train

    run_dir = tmp_path_factory.mktemp("warp_train") / "run"
    with pytest.MonkeyPatch.context() as mp:
        first_records = capture_updates(mp)
        first = train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}", "collector.workers=auto"), run_dir)
    saved = load_checked(run_dir / "checkpoints" / "last.pt")
    header, rows = read_log(run_dir)
    with pytest.MonkeyPatch.context() as mp:
        records = capture_updates(mp)
        resumed = train(tiny_cfg(f"total_frames={3 * FRAMES_PER_ITER}", f"resume={run_dir}"), run_dir)
    return run_dir, (first, first_records), saved, header, rows, resumed, records


@pytest.mark.slow
def test_a_warp_run_counts_its_frames_logs_every_column_and_writes_a_resumable_checkpoint(warp_run):
    from sparsevis.training.train_log import LOG_COLUMNS

    from sparsevis.envs.terrain import TERRAIN_KINDS

    run_dir, (first, batches), saved, header, rows, _, _ = warp_run
    assert (first["iteration"], first["frames"]) == (2, 2 * FRAMES_PER_ITER)
    assert saved["counters"]["frames"] == 2 * FRAMES_PER_ITER and saved["counters"]["iteration"] == 2
    assert saved["config"]["env"]["backend"] == "warp" and saved["config"]["device"] == "cpu"
    assert header == list(LOG_COLUMNS)
    assert [int(r["frames"]) for r in rows] == [FRAMES_PER_ITER, 2 * FRAMES_PER_ITER]
    for r, rec in zip(rows, batches):
        for key in (
            "policy_loss",
            "value_loss",
            "entropy_loss",
            "policy_noise",
            "episode_return",
            "episode_length",
            "success_rate",
            "falls_per_1k_steps",
            "fps",
            "reward_velocity",
        ):
            assert math.isfinite(float(r[key])), (key, r[key])
        assert float(r["episode_length"]) == 5.0  # every episode ran into the 5-step time limit
        # success: the ended episodes' last step; on flat ground it is not falling, on an
        # obstacle passing its end, which no robot does in 5 steps
        nxt = rec["batch"]["next"]
        done, success = nxt["done"][..., 0], nxt["success"][..., 0]
        assert float(r["success_rate"]) == pytest.approx(float(success[done].float().mean()))
        assert (nxt["task", "terrain"][..., 0][done & success] == TERRAIN_KINDS.index("flat")).all()
        # stage delta draws stairs half the time: their mean level is one of legged_gym's 0..9
        assert 0.0 <= float(r["terrain_level_stairs"]) <= 9.0
    levels = torch.tensor(saved["terrain_levels"]["levels"])
    assert levels.shape == (4, len(saved["terrain_levels"]["kinds"]))
    stairs = saved["terrain_levels"]["kinds"].index("stairs")
    assert ((levels[:, stairs] >= 0) & (levels[:, stairs] <= 9)).all()


@pytest.mark.slow
def test_a_resumed_warp_run_continues_from_last_pt(warp_run):
    from sparsevis.checkpoint import load_checked

    run_dir, _, saved, _, rows, resumed, records = warp_run
    assert (resumed["iteration"], resumed["frames"]) == (3, 3 * FRAMES_PER_ITER)
    _, after = read_log(run_dir)
    assert after[:2] == rows and int(after[2]["frames"]) == 3 * FRAMES_PER_ITER
    # the learner starts from the saved networks, the worlds from the saved terrain levels
    assert len(records) == 1
    before = records[0]["actor"]
    assert before.keys() == saved["policy"]["actor"].keys()
    assert all(torch.equal(before[k], saved["policy"]["actor"][k]) for k in before)
    first_levels = records[0]["batch"]["task", "levels"][:, 0]
    assert first_levels.tolist() == saved["terrain_levels"]["levels"]
    assert load_checked(run_dir / "checkpoints" / "last.pt")["counters"]["frames"] == 3 * FRAMES_PER_ITER


@pytest.mark.slow
def test_the_warp_run_draws_the_cpu_runs_episodes(warp_run, tmp_path):
    """The same config and seed on env.backend=mujoco: world i is sub-env i (episodes.py), so
    the first batch's tasks are the same; only the physics differs."""
    from sparsevis.training.loop import train

    import sparsevis.training.loop as loop

    records = []
    real = loop.ppo_update

    def first_batch(batch, *args, **kwargs):
        records.append(batch.clone())
        return real(batch, *args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(loop, "ppo_update", first_batch)
        train(
            tiny_cfg(f"total_frames={FRAMES_PER_ITER}", "env.backend=mujoco", "collector.workers=1"), tmp_path / "cpu"
        )
        train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), tmp_path / "warp")
    cpu, warp = records
    for key in (("task", "terrain"), ("task", "levels"), ("task", "level"), ("task", "obstacle_height")):
        torch.testing.assert_close(
            warp[key], cpu[key], rtol=0, atol=0, equal_nan=True, msg=str(key)
        )  # NaN: no obstacle
    # the first command of every episode (the yaw reference then follows each backend's heading)
    assert torch.equal(cpu["task", "command"][:, 0, :2], warp["task", "command"][:, 0, :2])


@pytest.mark.parametrize(
    "override, message",
    [
        ("collector.workers=2", r"collector.workers=2 with env.backend=warp: .*allowed: 1 or auto"),
        ("collector.backend=ray", r"collector.backend='ray' with env.backend=warp: .*allowed: local"),
        ("+critic=privileged", r"env.privileged_obs=true .* not implemented on env.backend=warp"),
        ("device=gpu", r"device='gpu'; allowed: cpu, cuda, cuda:N"),
    ],
)
def test_what_the_warp_backend_cannot_do_is_refused_before_any_work(tmp_path, override, message):
    need("mujoco_warp")
    from sparsevis.training.loop import train

    with pytest.raises(ValueError, match=message):  # at composition (the train schema's relations) or in train
        train(tiny_cfg(override), tmp_path / "run")
    assert not (tmp_path / "run").exists()


@pytest.mark.skipif(torch.cuda.is_available(), reason="a CUDA build of torch with a GPU can train on cuda")
@pytest.mark.parametrize("backend", ["warp", "mujoco"])
def test_device_cuda_is_refused_on_a_cpu_build_of_torch(tmp_path, backend):
    from sparsevis.training.loop import train

    if backend == "warp":
        need("mujoco_warp")
    with pytest.raises(
        ValueError, match=rf"device='cuda', but this torch {re.escape(torch.__version__)} is .*use device=cpu"
    ):
        train(tiny_cfg("device=cuda", f"env.backend={backend}"), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_device_cuda_needs_the_warp_backend_and_an_existing_gpu(monkeypatch):
    """On a (pretended) one-GPU machine: cuda:1 does not exist, the C MuJoCo env trains on the CPU."""
    from sparsevis.training.checks import resolve_device

    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 1)
    assert resolve_device(tiny_settings("device=cuda")) == torch.device("cuda")
    assert resolve_device(tiny_settings("device=cuda:0")) == torch.device("cuda:0")
    with pytest.raises(
        ValueError, match=r"device='cuda:1': this machine has 1 CUDA device\(s\); allowed: cuda:0 .. cuda:0"
    ):
        resolve_device(tiny_settings("device=cuda:1"))
    with pytest.raises(ValueError, match=r"device='cuda' with env.backend='mujoco': .*needs env.backend=warp"):
        resolve_device(tiny_settings("device=cuda", "env.backend=mujoco"))


def test_plus_gpu_warp_composes_legged_gyms_large_batch_ppo_and_passes_every_check():
    need("mujoco_warp")
    from sparsevis.training.checks import check_config, resolve_workers

    cfg = to_container(compose("train", ["+gpu=warp", "device=cpu"]))  # (cuda is refused on a CPU torch)
    algo = cfg["algo"]
    assert (cfg["env"]["backend"], cfg["env"]["num_envs"], algo["rollout_steps"]) == ("warp", 4096, 24)
    assert (algo["epochs"], algo["minibatches"], algo["critic_coeff"], algo["max_grad_norm"]) == (5, 4, 1.0, 1.0)
    assert cfg["env"]["num_envs"] * algo["rollout_steps"] // algo["minibatches"] == 24_576  # frames per minibatch
    settings, _ = check_config(cfg)
    assert resolve_workers(settings) == 1
    assert to_container(compose("train", ["+gpu=warp"]))["device"] == "cuda"


@pytest.mark.slow
def test_a_policy_trained_on_warp_is_evaluated_on_the_cpu_env_and_env_backend_warp_is_refused(warp_run, tmp_path):
    from sparsevis.evaluation.plan import compose_evaluate
    from sparsevis.evaluation.runner import evaluate
    from sparsevis.evaluation.scenarios import EvaluationError

    run_dir = warp_run[0]
    args = [
        f"checkpoint={run_dir}",
        "scenario=flat_vx05",
        "repetitions=2",
        "episode_length_s=0.2",
        "plots=false",
        "save_trajectories=false",
    ]
    overrides = [*args, "env.backend=warp"]
    cfg, choices = compose_evaluate(overrides)
    with pytest.raises(
        EvaluationError, match=r"env.backend='warp': evaluation runs on the CPU env only.*allowed: mujoco"
    ):
        evaluate(cfg, choices, overrides=overrides, out=str(tmp_path / "refused"), log=lambda _: None)
    assert not (tmp_path / "refused").exists()
    import sparsevis.envs

    built, real = [], sparsevis.envs.make_env

    def recording(cfg, **kwargs):
        built.append(type(env := real(cfg, **kwargs)).__name__)
        return env

    cfg, choices = compose_evaluate(args)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sparsevis.envs, "make_env", recording)
        result = evaluate(cfg, choices, overrides=args, out=str(tmp_path / "out"), log=lambda _: None)
    assert built == ["LocomotionEnv"]  # the run's config says warp; its policy walks on the CPU env
    assert list(result["summaries"]) == ["flat_vx05"] and result["summaries"]["flat_vx05"]["episodes"] == 2
