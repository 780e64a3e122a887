"""sparsevis.training.loop.train: a run, its directory, resume, refusal, stage switching, the std floor.

Runs are tiny (``_train_util.TINY``): 2 robots, 8 steps per iteration, 5-step episodes.
The shared runs (``smoke_run``, ``resumed_run``, ``stage_run``) live in conftest.py.
"""

from __future__ import annotations

import math
import os

import pytest
import torch
from omegaconf import OmegaConf

from _train_util import (
    logged,
    EPISODE_STEPS,
    FRAMES_PER_ITER,
    STAGE_SWITCH,
    env_for,
    finite,
    load_ckpt,
    log_lines,
    read_log,
    state_equal,
    tiny_cfg,
    tiny_settings,
)
from sparsevis.policy import POLICY_FORMAT, action_std_parameter, load_policy, policy_noise
from sparsevis.training.checks import usable_cores
from sparsevis.training.factories import make_learner
from sparsevis.training.loop import train
from sparsevis.training.train_log import LOG_COLUMNS
from sparsevis.training.update import ppo_update

TIMING = ("fps", "real_time_factor", "collect_s", "update_s", "wall_time_s")
NORM_COUNT = "module.0.module.0.module.norm.count"  # the actor's observation normaliser


# --------------------------------------------------------------------------- smoke
def test_smoke_log_has_the_columns_and_finite_losses(smoke_run):
    run_dir, counters, _ = smoke_run
    header, rows = read_log(run_dir)
    assert header == list(LOG_COLUMNS)
    assert [int(r["iteration"]) for r in rows] == [1, 2]
    assert [int(r["frames"]) for r in rows] == [FRAMES_PER_ITER, 2 * FRAMES_PER_ITER]
    assert counters["iteration"] == 2 and counters["frames"] == 2 * FRAMES_PER_ITER
    for r in rows:
        assert r["stage"] == "warmup"
        for key in (
            "policy_loss",
            "value_loss",
            "entropy_loss",
            "policy_noise",
            "episode_return",
            "falls_per_1k_steps",
            *TIMING,
            *(c for c in LOG_COLUMNS if c.startswith("reward_")),
        ):
            assert finite(r[key]), (key, r[key])
        assert float(r["value_loss"]) >= 0
        assert 0.2 <= float(r["policy_noise"]) < 1.1  # starts at init_std = 1


def test_logged_losses_are_the_updates_means(smoke_run):
    """policy_loss = surrogate + entropy (the paper's Fig. 4 'policy loss'), value_loss = critic."""
    run_dir, _, records = smoke_run
    _, rows = read_log(run_dir)
    for r, rec in zip(rows, records, strict=True):
        losses = rec["losses"]
        assert float(r["policy_loss"]) == logged(losses["loss_objective"] + losses["loss_entropy"])
        assert float(r["value_loss"]) == logged(losses["loss_critic"])
        assert float(r["entropy_loss"]) == logged(losses["loss_entropy"])


def test_smoke_writes_config_and_checkpoint(smoke_run):
    run_dir, _, _ = smoke_run
    written = OmegaConf.to_container(OmegaConf.load(run_dir / "config.yaml"))
    expected = tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}")
    assert written == expected | {"run_dir": written["run_dir"]}  # run_dir holds ${now}
    ckpt = load_ckpt(run_dir / "checkpoints" / "last.pt")
    assert {"policy", "optimizer", "curriculum", "counters", "rng", "config"} <= set(ckpt)
    assert ckpt["policy"]["format"] == POLICY_FORMAT
    assert ckpt["counters"]["iteration"] == 2 and ckpt["counters"]["frames"] == 2 * FRAMES_PER_ITER
    assert ckpt["policy"]["meta"]["frames"] == 2 * FRAMES_PER_ITER
    assert ckpt["policy"]["meta"]["seed"] == 0
    # the observation statistics travel with the weights: 2 batches of 16 observations
    assert float(ckpt["policy"]["actor"][NORM_COUNT]) == 2 * FRAMES_PER_ITER
    # no temporary file of the atomic save is left behind
    assert sorted(p.name for p in (run_dir / "checkpoints").iterdir()) == ["last.pt"]


def test_logged_policy_noise_is_the_saved_actors(smoke_run):
    run_dir, _, _ = smoke_run
    _, rows = read_log(run_dir)
    policy = load_policy(run_dir / "checkpoints" / "last.pt")
    std = action_std_parameter(policy.actor).detach().exp()
    assert float(rows[-1]["policy_noise"]) == logged(float(std.clamp_min(0.2).mean()))


def test_checkpoint_reloads_into_a_deterministic_acting_policy(smoke_run):
    run_dir, _, _ = smoke_run
    policy = load_policy(run_dir / "checkpoints" / "last.pt")
    assert policy.obs_keys == ["proprio", "rays"]
    env = env_for(policy, num_envs=2)
    try:
        td = env.reset()
        a1 = policy.act(td.clone())["action"]
        a2 = policy.act(td.clone())["action"]
        assert a1.shape == (2, 12)
        assert torch.isfinite(a1).all()
        assert torch.equal(a1, a2)
        assert torch.equal(a1, policy.act(td.clone())["loc"])  # deterministic = the mean
        out = env.step(policy.act(td.clone()))
        assert torch.isfinite(out["next", "proprio"]).all()
    finally:
        env.close()


def test_collection_is_on_policy_in_process(smoke_run):
    """Each batch was collected by the current weights (observation normaliser included)."""
    _, _, records = smoke_run
    assert len(records) == 2
    for rec in records:
        torch.testing.assert_close(rec["loc_now"], rec["batch"]["loc"], rtol=1e-5, atol=1e-6)
    # and the normaliser was updated between the two collections
    assert float(records[0]["actor"][NORM_COUNT]) == 0
    assert float(records[1]["actor"][NORM_COUNT]) == FRAMES_PER_ITER
    # the in-process env set this process to one thread; the update gets every core back
    assert all(rec["threads"] == usable_cores() for rec in records)


def test_a_run_is_reproducible_from_its_seed(tmp_path, smoke_run):
    """Same config, same seed: the same losses and returns, row by row, the same weights."""
    ref_dir, _, _ = smoke_run
    train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}"), tmp_path / "again")
    keep = [c for c in LOG_COLUMNS if c not in TIMING]
    rows_a, rows_b = read_log(ref_dir)[1], read_log(tmp_path / "again")[1]
    assert [[r[c] for c in keep] for r in rows_a] == [[r[c] for c in keep] for r in rows_b]
    assert state_equal(
        load_ckpt(ref_dir / "checkpoints" / "last.pt")["policy"]["actor"],
        load_ckpt(tmp_path / "again" / "checkpoints" / "last.pt")["policy"]["actor"],
    )


def test_logged_episode_statistics_are_the_batchs(smoke_run):
    """episode_return = the summed reward of each episode that ended (RewardSum reset on the
    collector's auto-resets), falls and reward terms as per-step rates of the batch."""
    run_dir, _, records = smoke_run
    _, rows = read_log(run_dir)
    first_batch = records[0]["batch"]
    for r, rec in zip(rows, records, strict=True):
        nxt = rec["batch"]["next"]
        done = nxt["done"].squeeze(-1)
        assert done.any()
        ret = nxt["episode_return"].squeeze(-1)
        assert float(r["episode_return"]) == logged(float(ret[done].mean()))
        assert float(r["falls_per_1k_steps"]) == logged(1000 * float(nxt["terminated"].sum()) / done.numel())
        for term in ("torque", "joint_velocity", "orientation", "velocity", "heading"):
            assert float(r[f"reward_{term}"]) == logged(float(nxt["reward_terms", term].mean()))
    # the first episodes of the run lie wholly in the first batch: return = sum of their rewards
    reward = first_batch["next", "reward"].squeeze(-1)
    ret = first_batch["next", "episode_return"].squeeze(-1)
    for env_idx in range(reward.shape[0]):
        ends = first_batch["next", "done"].squeeze(-1)[env_idx].nonzero().flatten().tolist()
        starts = [0] + [e + 1 for e in ends[:-1]]
        for s, e in zip(starts, ends):
            torch.testing.assert_close(ret[env_idx, e], reward[env_idx, s : e + 1].sum(), rtol=1e-5, atol=1e-5)
            assert e - s + 1 == EPISODE_STEPS


def test_episode_length_is_the_length_of_finished_episodes(smoke_run):
    """Episodes last exactly EPISODE_STEPS control steps here (time limit, no falls)."""
    run_dir, _, _ = smoke_run
    _, rows = read_log(run_dir)
    for r in rows:
        assert float(r["falls_per_1k_steps"]) == 0  # only time-limit ends
        assert float(r["episode_length"]) == logged(EPISODE_STEPS)


# --------------------------------------------------------------------------- refusal
def test_refuses_to_start_a_new_run_over_an_existing_one(smoke_run, no_env):
    run_dir, _, _ = smoke_run
    files = [run_dir / "train_log.csv", run_dir / "checkpoints" / "last.pt", run_dir / "config.yaml"]
    before = {p: (p.read_bytes(), os.stat(p).st_mtime_ns) for p in files}
    listing = sorted(p.relative_to(run_dir) for p in run_dir.rglob("*"))
    with pytest.raises(FileExistsError, match="already holds a run"):
        train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), run_dir)
    assert {p: (p.read_bytes(), os.stat(p).st_mtime_ns) for p in files} == before
    assert sorted(p.relative_to(run_dir) for p in run_dir.rglob("*")) == listing


def test_refuses_a_directory_holding_only_a_log(tmp_path, no_env):
    (tmp_path / "train_log.csv").write_text("iteration\n1\n")
    with pytest.raises(FileExistsError):
        train(tiny_cfg(f"total_frames={FRAMES_PER_ITER}"), tmp_path)
    assert (tmp_path / "train_log.csv").read_text() == "iteration\n1\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["train_log.csv"]


# --------------------------------------------------------------------------- resume
def test_resume_continues_counters_and_log(resumed_run):
    run_dir, saved, lines_before, counters, records = resumed_run
    lines = log_lines(run_dir)
    assert lines[: len(lines_before)] == lines_before  # appended, not rewritten
    assert sum(line.startswith("iteration,") for line in lines) == 1  # one header
    header, rows = read_log(run_dir)
    assert header == list(LOG_COLUMNS)
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3, 4]
    assert [int(r["frames"]) for r in rows] == [FRAMES_PER_ITER * k for k in (1, 2, 3, 4)]
    assert [int(r["stage_frames"]) for r in rows] == [FRAMES_PER_ITER * k for k in (1, 2, 3, 4)]
    wall = [float(r["wall_time_s"]) for r in rows]
    assert wall == sorted(wall) and wall[2] >= saved["counters"]["wall_time_s"]
    assert counters["iteration"] == 4 and counters["frames"] == 4 * FRAMES_PER_ITER
    assert len(records) == 2  # only the two new iterations were trained
    # the resumed config is written beside the original, which stays
    assert (run_dir / "config.yaml").is_file()
    assert len(list(run_dir.glob("config.resume-*.yaml"))) == 1
    ckpt = load_ckpt(run_dir / "checkpoints" / "last.pt")
    assert ckpt["counters"]["iteration"] == 4
    assert ckpt["curriculum"]["frames_in_stage"] == 4 * FRAMES_PER_ITER
    assert ckpt["curriculum"]["total_frames"] == 4 * FRAMES_PER_ITER


def test_resume_starts_from_the_saved_weights_and_optimiser(resumed_run):
    _, saved, _, _, records = resumed_run
    first = records[0]
    assert state_equal(first["actor"], saved["policy"]["actor"])  # normaliser statistics included
    assert float(first["actor"][NORM_COUNT]) == 2 * FRAMES_PER_ITER
    assert state_equal(first["optim"], saved["optimizer"])
    assert int(first["optim"]["state"][0]["step"]) == 2 * 4 * 2  # iterations x epochs x minibatches
    # and the resumed run kept collecting on-policy
    for rec in records:
        torch.testing.assert_close(rec["loc_now"], rec["batch"]["loc"], rtol=1e-5, atol=1e-6)


def test_resume_a_finished_curriculum_trains_nothing(stage_run, copy_run):
    run_dir = copy_run(stage_run[0])
    lines = log_lines(run_dir)
    counters = train(tiny_cfg(*STAGE_SWITCH, f"resume={run_dir}"), run_dir)
    assert log_lines(run_dir) == lines
    assert counters["iteration"] == 2


def test_resume_with_the_budget_already_spent_is_refused_naming_it(smoke_run, copy_run):
    run_dir = copy_run(smoke_run[0])
    lines = log_lines(run_dir)
    with pytest.raises(ValueError, match=f"total_frames={2 * FRAMES_PER_ITER} is already reached: .* has trained"):
        train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}", f"resume={run_dir}"), run_dir)
    with pytest.raises(ValueError, match=r"max_hours=1e-06 is already spent: .* has trained 0.00 h"):
        train(tiny_cfg("max_hours=0.000001", f"resume={run_dir}"), run_dir)
    assert log_lines(run_dir) == lines


def test_resume_after_a_kill_between_checkpoints_does_not_repeat_iterations(resumed_run, copy_run):
    from sparsevis.checkpoint import atomic_save

    src, saved, _, _, _ = resumed_run
    run_dir = copy_run(src)
    # a run killed after logging iterations 3 and 4 but before checkpointing them
    # (checkpoint_every > 1): last.pt still holds iteration 2
    atomic_save(saved, run_dir / "checkpoints" / "last.pt")
    train(tiny_cfg(f"total_frames={3 * FRAMES_PER_ITER}", f"resume={run_dir}"), run_dir)
    _, rows = read_log(run_dir)
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3]


def test_resume_continues_the_run_named_by_resume(smoke_run, copy_run, tmp_path):
    run_dir = copy_run(smoke_run[0])
    other = tmp_path / "elsewhere"
    train(tiny_cfg(f"total_frames={3 * FRAMES_PER_ITER}", f"resume={run_dir}"), other)
    _, rows = read_log(run_dir)
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3]


def test_a_resumed_run_does_not_read_its_init_from_again(stage_run, tmp_path):
    # a run started from a policy file, continued after that file is gone (or where its recorded
    # path does not exist: a clone elsewhere): last.pt holds the weights
    init = tmp_path / "init.pt"
    init.write_bytes((stage_run[0] / "checkpoints" / "stage_warmup.pt").read_bytes())
    run_dir = tmp_path / "run"
    train(tiny_cfg(f"init_from={init}", f"total_frames={FRAMES_PER_ITER}"), run_dir)
    saved = load_ckpt(run_dir / "checkpoints" / "last.pt")
    init.unlink()
    train(tiny_cfg(f"init_from={init}", f"total_frames={2 * FRAMES_PER_ITER}", f"resume={run_dir}"), run_dir)
    _, rows = read_log(run_dir)
    assert [int(r["iteration"]) for r in rows] == [1, 2]
    assert load_ckpt(run_dir / "checkpoints" / "last.pt")["counters"]["iteration"] == 2
    assert saved["counters"]["iteration"] == 1
    # a new run from the missing file is still refused before any work
    with pytest.raises(FileNotFoundError, match="init_from"):
        train(tiny_cfg(f"init_from={init}"), tmp_path / "new")


def test_resume_needs_a_run_directory(tmp_path, no_env):
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="holds no config.yaml: not a training run directory"):
        train(tiny_cfg(f"resume={tmp_path / 'empty'}"), tmp_path / "empty")
    with pytest.raises(FileNotFoundError, match="resume"):
        train(tiny_cfg(f"resume={tmp_path / 'missing'}"), tmp_path / "missing")
    assert not (tmp_path / "missing").exists()
    assert list((tmp_path / "empty").iterdir()) == []


# --------------------------------------------------------------------------- stages
def test_stage_ends_on_policy_noise_and_the_next_starts(stage_run):
    """min_policy_noise above init_std: every stage ends after its first update."""
    run_dir, counters, records = stage_run
    _, rows = read_log(run_dir)
    assert [r["stage"] for r in rows] == ["warmup", "alpha"]
    assert [int(r["stage_frames"]) for r in rows] == [FRAMES_PER_ITER, FRAMES_PER_ITER]
    assert counters["iteration"] == 2
    warm = load_policy(run_dir / "checkpoints" / "stage_warmup.pt")
    assert warm.meta["stage"] == "warmup"
    assert warm.meta["iteration"] == 1 and warm.meta["frames"] == FRAMES_PER_ITER
    assert [h["stage"] for h in warm.meta["stage_history"]] == ["warmup"]
    assert warm.meta["stage_history"][0]["reason"] == "noise"
    # a policy file (not a training checkpoint) holding the policy after update 1,
    # the one alpha started from
    raw = load_ckpt(run_dir / "checkpoints" / "stage_warmup.pt")
    assert raw["format"] == POLICY_FORMAT and "optimizer" not in raw
    assert state_equal(raw["actor"], records[1]["actor"])
    alpha = load_policy(run_dir / "checkpoints" / "stage_alpha.pt")
    assert alpha.meta["stage"] == "alpha"
    assert [h["stage"] for h in alpha.meta["stage_history"]] == ["warmup", "alpha"]
    last = load_ckpt(run_dir / "checkpoints" / "last.pt")
    assert last["policy"]["meta"]["stage"] == "done"
    assert last["curriculum"]["finished"] is True


def test_alpha_batches_come_from_alpha_tasks(stage_run):
    """After the switch the collector samples the next stage's tasks: warm-up is flat only."""
    from sparsevis.envs.terrain import TERRAIN_KINDS

    _, _, records = stage_run
    flat = TERRAIN_KINDS.index("flat")
    warm_terrains = records[0]["batch"]["task", "terrain"]
    assert (warm_terrains == flat).all()
    cmd = records[0]["batch"]["task", "command"]
    assert (cmd[..., 1] == 0).all() and (cmd[..., 0] >= 0).all()  # vy = 0, forward only
    # alpha: obstacles enter p(T) (seeded run: this batch holds some), forward 0.15-0.7 m/s on them
    terrains = records[1]["batch"]["task", "terrain"].squeeze(-1)
    cmd = records[1]["batch"]["task", "command"]
    assert set(terrains.unique().tolist()) <= {TERRAIN_KINDS.index(k) for k in ("flat", "step", "ramp", "stairs")}
    obstacle = terrains != flat
    assert obstacle.any()
    assert ((cmd[..., 0][obstacle] >= 0.15) & (cmd[..., 0][obstacle] <= 0.7)).all()
    assert (cmd[..., 1] == 0).all()


def test_a_stage_alone_from_an_init_policy(stage_run, tmp_path, capture_updates):
    """``stage: alpha`` (set in the composed config) with ``init_from``: alpha alone, from those weights."""
    init = stage_run[0] / "checkpoints" / "stage_warmup.pt"
    cfg = tiny_cfg("curriculum.min_policy_noise=1.5", f"init_from={init}")
    cfg["stage"] = "alpha"
    run_dir = tmp_path / "alpha"
    train(cfg, run_dir)
    _, rows = read_log(run_dir)
    assert [r["stage"] for r in rows] == ["alpha"]  # alone: beta.. are not trained
    assert state_equal(capture_updates[0]["actor"], load_ckpt(init)["actor"])
    assert load_ckpt(run_dir / "checkpoints" / "stage_alpha.pt")["meta"]["stage"] == "alpha"


def test_stage_override_from_the_command_line_composes():
    cfg = tiny_cfg("stage=alpha")
    assert cfg["stage"] == "alpha"


def test_curriculum_start_and_stop_after_train_one_stage(stage_run, tmp_path):
    init = stage_run[0] / "checkpoints" / "stage_warmup.pt"
    run_dir = tmp_path / "run"
    train(
        tiny_cfg(
            "curriculum.min_policy_noise=1.5",
            "curriculum.start=alpha",
            "curriculum.stop_after=alpha",
            f"init_from={init}",
        ),
        run_dir,
    )
    assert [r["stage"] for r in read_log(run_dir)[1]] == ["alpha"]


def test_init_from_a_shipped_policy_by_name(tmp_path, capture_updates):
    """init_from=<name of policies/...> starts from that policy's weights."""
    run_dir = tmp_path / "run"
    train(tiny_cfg("init_from=anymal_b_warmup", "curriculum.start=alpha", "total_frames=16"), run_dir)
    shipped = load_policy("anymal_b_warmup").actor.state_dict()
    assert state_equal(capture_updates[0]["actor"], shipped)


def test_an_unknown_init_from_names_the_shipped_policies(tmp_path, no_env):
    with pytest.raises(
        FileNotFoundError,
        match=r"init_from='anymal_x': checkpoint 'anymal_x' does not exist; shipped policies: .*anymal_b_warmup",
    ):
        train(tiny_cfg("init_from=anymal_x"), tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_init_from_a_policy_reading_other_observations_is_refused(tmp_path, blind_run, no_env):
    with pytest.raises(ValueError, match="reads"):
        train(tiny_cfg(f"init_from={blind_run / 'checkpoints' / 'last.pt'}"), tmp_path / "run")


# --------------------------------------------------------------------------- std floor
def test_std_floor_holds_after_every_update(tmp_path, capture_updates):
    """A large lr pushes the log-std around; it never drops below log(min_std)."""
    run_dir = tmp_path / "run"
    train(
        tiny_cfg(
            "policy.init_std=0.25",
            "policy.min_std=0.2",
            "algo.lr=0.05",
            "algo.entropy_coeff=0",
            f"total_frames={3 * FRAMES_PER_ITER}",
        ),
        run_dir,
    )
    floor = math.log(0.2)
    log_stds = torch.stack([rec["log_std_after"] for rec in capture_updates])
    assert (log_stds >= floor - 1e-6).all()
    assert torch.isclose(log_stds, torch.full_like(log_stds, floor), atol=1e-6).any(), (
        "the lr pushed no action dimension to the floor: the test checks nothing"
    )
    policy = load_policy(run_dir / "checkpoints" / "last.pt")
    assert (action_std_parameter(policy.actor).detach() >= floor - 1e-6).all()
    assert policy_noise(policy.actor, 0.2) >= 0.2
    _, rows = read_log(run_dir)
    assert all(float(r["policy_noise"]) >= 0.2 - 1e-6 for r in rows)
    for rec in capture_updates:  # the collecting distribution never went below the floor
        assert (rec["batch"]["scale"] >= 0.2 - 1e-6).all()


# --------------------------------------------------------------------------- budget, checkpoints
def test_max_hours_stops_and_checkpoints(tmp_path):
    run_dir = tmp_path / "run"
    counters = train(tiny_cfg("max_hours=1e-9"), run_dir)
    assert counters["iteration"] == 1
    assert load_ckpt(run_dir / "checkpoints" / "last.pt")["counters"]["iteration"] == 1


def test_periodic_checkpoints(tmp_path, monkeypatch):
    import sparsevis.training.loop as train_mod

    saved = []
    real = train_mod.save_checked

    def spy(obj, path):
        saved.append((os.path.basename(path), obj["counters"]["iteration"] if "counters" in obj else None))
        real(obj, path)

    monkeypatch.setattr(train_mod, "save_checked", spy)
    train(tiny_cfg("checkpoint_every=2", f"total_frames={3 * FRAMES_PER_ITER}"), tmp_path / "run")
    assert ("last.pt", 2) in saved and ("last.pt", 1) not in saved
    assert saved[-1] == ("last.pt", 3)


def test_snapshots_are_kept_policies_named_by_frames(tmp_path):
    """snapshot_every=2 keeps the policy of iterations 2 and 4 beside last.pt; each loads as a
    policy (what evaluate's checkpoint= reads) holding that iteration's frames."""
    from sparsevis.checkpoint import load_checked

    run_dir = tmp_path / "run"
    train(tiny_cfg("snapshot_every=2", f"total_frames={5 * FRAMES_PER_ITER}"), run_dir)
    names = sorted(p.name for p in (run_dir / "checkpoints").iterdir())
    assert names == [f"frames_{2 * FRAMES_PER_ITER:010d}.pt", f"frames_{4 * FRAMES_PER_ITER:010d}.pt", "last.pt"]
    snap = load_checked(run_dir / "checkpoints" / names[1])
    assert snap["meta"]["frames"] == 4 * FRAMES_PER_ITER and "optimizer" not in snap


def test_checkpoint_every_zero_is_rejected_before_training(tmp_path, no_env):
    with pytest.raises(ValueError, match="checkpoint_every"):
        train(tiny_cfg("checkpoint_every=0", f"total_frames={FRAMES_PER_ITER}"), tmp_path / "run")


# --------------------------------------------------------------------------- two workers
def test_two_worker_collection(tmp_path, capture_updates):
    """MultiSyncCollector path: frames per iteration = num_envs * rollout_steps, on-policy
    batches (weights and normaliser statistics reach the workers)."""
    run_dir = tmp_path / "run"
    train(tiny_cfg("collector.workers=2", "env.num_envs=4", f"total_frames={2 * 4 * 8}"), run_dir)
    _, rows = read_log(run_dir)
    assert [int(r["frames"]) for r in rows] == [32, 64]
    assert all(finite(r["policy_loss"]) and finite(r["value_loss"]) for r in rows)
    assert len(capture_updates) == 2
    for rec in capture_updates:
        assert rec["batch"].shape == (4, 8)
        torch.testing.assert_close(rec["loc_now"], rec["batch"]["loc"], rtol=1e-5, atol=1e-6)
    assert float(capture_updates[1]["actor"][NORM_COUNT]) == 32
    # The workers wait during the update, so it runs on every core (not cores - workers).
    assert all(rec["threads"] == usable_cores() for rec in capture_updates)


def _counting(gae):
    calls = []

    def counted(batch):
        calls.append(batch.numel())
        return gae(batch)

    return counted, calls


@pytest.mark.parametrize("every_epoch, expected_calls", [(False, 1), (True, 4)])
def test_advantages_once_per_update_or_every_epoch(tmp_path, capture_updates, every_epoch, expected_calls):
    """By default GAE runs once, before the first epoch (raisimGymTorch); with
    algo.advantage_every_epoch it runs before each of the 4 epochs (torchrl's recipe)."""
    cfg = tiny_cfg("total_frames=16")
    train(cfg, tmp_path / "run")
    batch = capture_updates[0]["batch"]
    settings = tiny_settings("total_frames=16", f"algo.advantage_every_epoch={every_epoch}")
    actor, critic, _, loss, gae, optim = make_learner(settings, None)
    expected = batch.clone()
    with torch.no_grad():
        gae(expected)  # the advantages of the critic before any step
    counted, calls = _counting(gae)
    ppo_update(batch, loss, counted, optim, settings.algo, settings.policy.min_std, actor)
    assert settings.algo.epochs == 4 and calls == [batch.numel()] * expected_calls
    if every_epoch:  # recomputed with a critic that has taken 3 epochs of steps
        assert not torch.allclose(batch["advantage"], expected["advantage"])
    else:
        torch.testing.assert_close(batch["advantage"], expected["advantage"])


def test_advantage_every_epoch_must_be_a_bool(tmp_path, no_env):
    # refused at composition by the schema (OmegaConf reads yes/no/on/off as booleans)
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException, match=r"algo\.advantage_every_epoch=maybe") as info:
        train(tiny_cfg("algo.advantage_every_epoch=maybe"), tmp_path / "run")
    assert "'maybe' is not a valid bool" in str(info.value.__cause__)
    assert not (tmp_path / "run").exists()


def test_resume_continues_with_the_runs_own_config(tmp_path):
    """A resumed run keeps what it was trained with (here algo.lr, env.reward.fall_penalty) and
    takes only the budget and run-time settings from the new command line; a command line
    that changes anything else is refused, naming each key (tests/train/test_faults.py)."""
    run_dir = tmp_path / "run"
    train(tiny_cfg("total_frames=16", "algo.lr=3e-4", "env.reward.fall_penalty=-7"), run_dir)
    counters = train(
        tiny_cfg(f"resume={run_dir}", "total_frames=32", "algo.lr=3e-4", "env.reward.fall_penalty=-7"),
        tmp_path / "elsewhere",
    )
    assert counters["frames"] == 32
    resumed = sorted(run_dir.glob("config.resume-*.yaml"))
    assert len(resumed) == 1
    cfg = OmegaConf.load(resumed[0])
    assert cfg.algo.lr == pytest.approx(3e-4) and cfg.env.reward.fall_penalty == -7
    assert cfg.total_frames == 32
    assert not (tmp_path / "elsewhere").exists()


def test_resuming_a_run_saved_before_advantage_every_epoch_keeps_its_schedule(tmp_path):
    """Runs saved before the key existed recomputed GAE every epoch; resumed, they still do."""
    run_dir = tmp_path / "run"
    train(tiny_cfg("total_frames=16"), run_dir)
    saved = OmegaConf.load(run_dir / "config.yaml")
    del saved.algo["advantage_every_epoch"]
    OmegaConf.save(saved, run_dir / "config.yaml")
    train(tiny_cfg(f"resume={run_dir}", "total_frames=32"), run_dir)
    resumed = OmegaConf.load(sorted(run_dir.glob("config.resume-*.yaml"))[0])
    assert resumed.algo.advantage_every_epoch is True
