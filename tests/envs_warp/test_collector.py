"""TorchRL's collector drives the Warp env as it does the CPU env (auto-reset through
``_reset`` masks, the actor's stochastic actions), with GAE on the collected batch."""

from __future__ import annotations

import pytest
import torch
from torchrl.collectors import Collector
from torchrl.envs import TransformedEnv
from torchrl.objectives.value import GAE

from _extras import need

need("mujoco_warp")

pytestmark = pytest.mark.slow


def test_collector_and_gae_on_warp_env():
    import sparsevis
    from sparsevis.envs.factory import default_env_config
    from sparsevis.envs.warp import WarpLocomotionEnv
    from sparsevis.transforms import sensor_pipeline

    policy = sparsevis.load_policy("anymal_b_delta")
    cfg = default_env_config()
    cfg["episode_length_s"] = 0.1  # 10 steps: every robot resets within a batch
    env = TransformedEnv(WarpLocomotionEnv(cfg, num_envs=4, seed=0, device="cpu"), sensor_pipeline())
    collector = Collector(
        env, policy.actor, frames_per_batch=4 * 12, total_frames=2 * 4 * 12, auto_register_policy_transforms=False
    )  # as train.py builds it
    gae = GAE(gamma=0.99, lmbda=0.95, value_network=policy.critic)
    batches = 0
    for batch in collector:
        assert batch.batch_size == torch.Size([4, 12])
        assert batch["next", "truncated"].any()  # the time limit ended episodes mid-batch
        assert torch.isfinite(batch["next", "reward"]).all() and torch.isfinite(batch["rays"]).all()
        with torch.no_grad():
            gae(batch)
        assert torch.isfinite(batch["advantage"]).all()
        batches += 1
    collector.shutdown()
    assert batches == 2
