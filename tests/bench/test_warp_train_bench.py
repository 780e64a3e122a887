"""``bench train --backend warp``: the two configs it compares, and its timed training."""

from __future__ import annotations

import pytest

from _extras import need


def test_both_backends_train_one_config_with_a_small_batch_on_warps_cpu_device():
    from sparsevis.bench.warp_train import backend_configs

    cpu, warp = backend_configs(["seed=3"], device="cpu")
    assert (cpu["env"]["backend"], cpu["device"], cpu["collector"]["workers"]) == ("mujoco", "cpu", "auto")
    assert (warp["env"]["backend"], warp["device"], warp["collector"]["workers"]) == ("warp", "cpu", 1)
    for cfg in (cpu, warp):
        assert (cfg["env"]["num_envs"], cfg["algo"]["rollout_steps"], cfg["seed"]) == (16, 16, 3)
    # a named batch wins; +gpu=warp keeps its 4,096 x 24 and the CPU backend still gets every core
    cpu, warp = backend_configs(["+gpu=warp"], device="cuda")
    assert (warp["env"]["num_envs"], warp["algo"]["rollout_steps"], warp["device"]) == (4096, 24, "cuda")
    assert (cpu["env"]["num_envs"], cpu["device"], cpu["collector"]["workers"]) == (4096, "cpu", "auto")
    _, warp = backend_configs(["env.num_envs=4"], device="cpu")
    assert (warp["env"]["num_envs"], warp["algo"]["rollout_steps"]) == (4, 100)


@pytest.mark.slow
def test_the_timed_training_counts_the_frames_of_its_timed_iterations_only():
    need("mujoco_warp")
    from sparsevis.bench.warp_train import backend_configs, timed_training
    from sparsevis.config import typed_config

    _, warp = backend_configs(["env.num_envs=4", "algo.rollout_steps=4", "algo.minibatches=2"], device="cpu")
    out = timed_training(typed_config("train", warp), iterations=2)
    assert out["frames"] == 2 * 4 * 4 and out["workers"] == 1  # the first iteration is not counted
    assert out["collect_s"] > 0 and out["update_s"] > 0 and out["first_iteration_s"] > 0
    assert out["frames_per_s"] == pytest.approx(out["frames"] / (out["collect_s"] + out["update_s"]))
