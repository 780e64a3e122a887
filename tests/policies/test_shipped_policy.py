"""Regression test of the shipped artifacts: every policy under policies/ walks.

Issue: on flat ground with a 0.5 m/s forward command it must walk at least 2 m forward in
5 s without falling, with deterministic actions (the mean of its action distribution), in
the env and sensor pipeline it was trained with.
"""

import pytest
import torch
from torchrl.envs import TransformedEnv

import sparsevis
from sparsevis.envs import make_env
from sparsevis.transforms import sensor_pipeline

from sparsevis.demo import DEMO_POLICY
from sparsevis.policy import shipped_policies
from sparsevis.schema import EnvConfig, TransformsConfig

SHIPPED = sorted(shipped_policies())  # policies/<name>: anymal_b_<stage>


def test_every_stage_reached_is_shipped_and_the_demo_shows_one():
    assert {"anymal_b_warmup", "anymal_b_alpha", "anymal_b_beta", "anymal_b_gamma", "anymal_b_delta"} <= set(SHIPPED)
    assert DEMO_POLICY in SHIPPED


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_loads_with_its_provenance(name):
    policy = sparsevis.load_policy(name)
    for key in ("stage", "frames", "wall_time_s", "seed", "commit"):
        assert key in policy.meta, key
    assert name == f"anymal_b_{policy.meta['stage']}"
    assert policy.obs_keys == ["proprio", "rays"]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_carries_its_configs_typed_with_the_papers_sensor(name):
    """The env and sensor-pipeline configs come typed (checked once, on load): the paper's fan
    of 11 rays clipped to 0.1-8 m, the 100 Hz control step; saved before a key existed, the
    schema's default (no history)."""
    policy = sparsevis.load_policy(name)
    assert isinstance(policy.env, EnvConfig) and isinstance(policy.transforms, TransformsConfig)
    assert policy.env.sensor.n_rays == 11 == policy.env_cfg["sensor"]["n_rays"]
    assert (policy.transforms.clip.low, policy.transforms.clip.high) == (0.1, 8.0)
    assert policy.env.control_dt == pytest.approx(0.01)
    assert policy.transforms.history.frames == 0


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_walks_two_metres_in_five_seconds_on_flat_ground(name):
    policy = sparsevis.load_policy(name)
    cfg = dict(policy.env_cfg)
    cfg.update(num_envs=2, episode_length_s=5.0)
    cfg["task"] = {**cfg["task"], "terrain": "flat", "vx": [0.5, 0.5], "vy": [0.0, 0.0], "zero_below": 0.0}
    env = TransformedEnv(make_env(cfg, seed=7), sensor_pipeline(policy.transforms_cfg))
    td = env.reset()
    x0 = td["base_pos"][:, 0].clone()
    fell = torch.zeros(2, dtype=torch.bool)
    for _ in range(500):  # 5 s at 100 Hz
        td = env.step(policy.act(td))["next"]
        fell |= td["terminated"].squeeze(-1)
    distance = td["base_pos"][:, 0] - x0
    assert not fell.any(), f"the shipped policy fell: {fell.tolist()}"
    assert (distance >= 2.0).all(), f"walked only {distance.tolist()} m in 5 s at 0.5 m/s"
