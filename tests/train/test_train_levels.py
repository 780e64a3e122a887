"""Terrain levels in training: saved in last.pt, back to the same robots on resume, at a
stage change and across collector worker processes; the contact A/B candidate's log."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import torch

from _train_util import FRAMES_PER_ITER, STAGE_SWITCH, finite, load_ckpt, read_log, tiny_cfg, tiny_settings
from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.training.factories import make_collector, make_learner
from sparsevis.training.loop import train

# legged_gym's rules on stairs and steps, start levels anywhere in 0..9: the robots differ.
LEVELS = ("+terrain_levels=legged_gym", "env.terrain_levels.max_init_level=9")
OBSTACLES = [TERRAIN_KINDS.index(k) for k in ("step", "stairs")]


def test_a_resumed_run_starts_from_the_levels_saved_in_last_pt(tmp_path, capture_updates):
    run_dir = tmp_path / "run"
    first = (*LEVELS, "+contacts=legged_gym", "stage=delta")
    train(tiny_cfg(*first, f"total_frames={2 * FRAMES_PER_ITER}"), run_dir)
    records = list(capture_updates)
    saved = load_ckpt(run_dir / "checkpoints" / "last.pt")["terrain_levels"]
    last_batch = records[-1]["batch"]
    assert saved["kinds"] == list(TERRAIN_KINDS)
    assert torch.equal(torch.tensor(saved["levels"]), last_batch["next", "task", "levels"][:, -1])
    assert all(0 <= v <= 9 for row in saved["levels"] for v in np.array(row)[OBSTACLES])
    train(tiny_cfg(*first, f"total_frames={3 * FRAMES_PER_ITER}", f"resume={run_dir}"), run_dir)
    resumed = capture_updates[len(records) :]
    # robot i starts the resumed run at robot i's saved levels
    assert torch.equal(resumed[0]["batch"]["task", "levels"][:, 0], torch.tensor(saved["levels"]))
    header, rows = read_log(run_dir)
    assert "reward_collision" in header and all(finite(r["reward_collision"]) for r in rows)
    assert all(float(r["reward_collision"]) <= 0 for r in rows)


def test_the_levels_carry_over_a_curriculum_stage_change(tmp_path, capture_updates):
    train(tiny_cfg(*LEVELS, *STAGE_SWITCH), tmp_path / "run")
    warmup, alpha = capture_updates[0]["batch"], capture_updates[1]["batch"]
    assert torch.equal(alpha["task", "levels"][:, 0], warmup["next", "task", "levels"][:, -1])


def test_worker_processes_give_robot_i_its_own_levels():
    cfg = tiny_settings(*LEVELS, "env.num_envs=4", "collector.workers=2")
    actor, *_ = make_learner(cfg, None)
    initial = np.full((4, len(TERRAIN_KINDS)), -1)
    initial[:, OBSTACLES[0]], initial[:, OBSTACLES[1]] = (0, 3, 6, 9), (9, 7, 5, 1)
    from sparsevis.curriculum import curriculum_from_config

    sampler = curriculum_from_config(asdict(cfg.curriculum)).current_sampler()
    collector = make_collector(cfg, actor, sampler, seed=0, initial_levels=initial)
    try:
        batch = next(iter(collector))
    finally:
        collector.shutdown()
    assert torch.equal(batch["task", "levels"][:, 0], torch.from_numpy(initial))
