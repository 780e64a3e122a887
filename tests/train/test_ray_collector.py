"""``collector.backend=ray``: torchrl's Ray collector on a local Ray instance with two
workers gives the local collector's batches and follows the learner's weights."""

from __future__ import annotations

from dataclasses import asdict

import torch

from _train_util import FRAMES_PER_ITER, read_log, tiny_cfg, tiny_settings
from _extras import need

RAY = ("collector.backend=ray", "collector.workers=2")


def first_batch(collector):
    try:
        return next(iter(collector))
    finally:
        collector.shutdown()


def test_ray_batches_match_the_local_collector_and_follow_the_weights():
    need("ray")
    from sparsevis.curriculum import curriculum_from_config
    from sparsevis.training.factories import make_collector, make_learner

    cfg_ray, cfg_local = tiny_settings(*RAY), tiny_settings("collector.workers=2")
    actor = make_learner(cfg_ray, None)[0]
    sampler = curriculum_from_config(asdict(cfg_ray.curriculum)).current_sampler()
    local = first_batch(make_collector(cfg_local, actor, sampler, seed=0))

    collector = make_collector(cfg_ray, actor, sampler, seed=0)
    try:
        batches = iter(collector)
        remote = next(batches)
        with torch.no_grad():  # the learner's update, then the weights reach the Ray workers
            for p in actor.parameters():
                p.add_(0.05)
        collector.update_policy_weights_()
        after = next(batches)
    finally:
        collector.shutdown()
    assert remote.batch_size == local.batch_size == torch.Size([2, 8])
    assert set(remote.keys(True, True)) == set(local.keys(True, True))
    for key in local.keys(True, True):
        assert remote.get(key).shape == local.get(key).shape and remote.get(key).dtype == local.get(key).dtype, key
    with torch.no_grad():
        loc_now = actor(after.select("proprio", "rays").clone())["loc"]
        loc_before = actor(remote.select("proprio", "rays").clone())["loc"]
    torch.testing.assert_close(after["loc"], loc_now)  # acted with the updated weights
    assert not torch.allclose(remote["loc"], loc_before)  # (which differ from the first ones)


def test_training_runs_on_ray_workers(tmp_path):
    need("ray")
    from sparsevis.training.loop import train

    counters = train(tiny_cfg(*RAY, f"total_frames={2 * FRAMES_PER_ITER}"), tmp_path / "run")
    assert counters["frames"] == 2 * FRAMES_PER_ITER
    _, rows = read_log(tmp_path / "run")
    assert [int(r["frames"]) for r in rows] == [16, 32]


def test_an_unknown_backend_is_refused_before_anything_runs():
    import pytest

    from sparsevis.training.checks import check_config

    with pytest.raises(ValueError, match=r"collector\.backend='spark' must be one of \['local', 'ray'\]"):
        check_config(tiny_cfg("collector.backend=spark"))
    with pytest.raises(ValueError, match=r"collector\.ray\.num_cpus_per_worker=0\.0 must be > 0"):
        check_config(tiny_cfg(*RAY, "collector.ray.num_cpus_per_worker=0"))
