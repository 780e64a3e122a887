"""Every sensor fault and the ray history in one ``ParallelEnv`` (TorchRL's contract for
transforms inside spawned workers): the specs hold through the whole chain, a rollout is
reproducible from the env's seed, each fault shows, and the history is the past of the
readings the policy saw. One spawn for all of them: the per-transform tests use ``SerialEnv``."""

from __future__ import annotations

import torch
from torchrl.envs import ParallelEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from _ray_mock_env import NUM_RAYS, RayMockEnv, clean_rays
from sparsevis.transforms import RayClip, sensor_pipeline

EVERY_FAULT = dict(
    scale={"std": 0.05},
    bias={"std": 0.05},
    stuck={"p": 0.3},
    spikes={"p": 0.2, "low": 0.2, "high": 0.4},
    dropout={"p": 0.2},
    latency={"steps": 2},
    history={"frames": 2, "stride": 1},
)


def _mock_with_every_fault():  # module level: picklable for ParallelEnv's spawn
    return TransformedEnv(RayMockEnv(max_steps=50), sensor_pipeline(**EVERY_FAULT))


def test_every_fault_and_the_history_in_spawned_workers():
    assert [type(t).__name__ for t in sensor_pipeline(**EVERY_FAULT)] == [
        "RayClip", "RayScale", "RayBias", "RayStuck", "RaySpikes", "RayDropout", "RayLatency", "RayHistory"
    ]  # fmt: skip
    env = ParallelEnv(2, _mock_with_every_fault, mp_start_method="spawn")
    try:
        check_env_specs(env)
        env.set_seed(3)
        a = env.rollout(12)
        env.set_seed(3)
        b = env.rollout(12)
    finally:
        env.close()
    assert torch.equal(a["rays"], b["rays"]) and torch.equal(a["ray_history"], b["ray_history"])  # from the seed
    assert not torch.equal(a["rays"][0], a["rays"][1])  # each worker draws its own faults
    clean = RayClip()._apply_transform(clean_rays(torch.arange(12)))
    rays = a["rays"][:, 3:]  # past the latency's first readings
    assert ((rays - clean[1:10]).abs() > 1e-6).any()  # bias and scale
    far = rays[..., 3:9]  # rays 4-9: 1.5-4 m clean, inside the range
    assert (far == 8.0).any() and ((far >= 0.2) & (far <= 0.4)).any()  # no echo, spikes
    assert torch.equal(a["ray_history"][:, 1:, :NUM_RAYS], a["rays"][:, :-1])  # the last step's reading
    assert torch.equal(a["ray_history"][:, 2:, NUM_RAYS:], a["rays"][:, :-2])  # and the one before
