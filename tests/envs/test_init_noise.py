"""env.init_noise: the uniform noise on an episode's initial joint angles and heading.

proprio layout (sparsevis.envs.task): 0 base height, 4 heading error, 7-18 joint angles.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import torch

from sparsevis.envs import make_env, validate_env_config
from sparsevis.envs.factory import upgrade_env_config


def _cfg(env_cfg, joint_pos=0.0, base_yaw=0.0, num_envs=8, terrain="flat"):
    cfg = copy.deepcopy(env_cfg)
    cfg.update(num_envs=num_envs, init_noise={"joint_pos": joint_pos, "base_yaw": base_yaw})
    cfg["task"] = {**cfg["task"], "terrain": terrain, "vx": [0.5, 0.5], "zero_below": 0.0}
    return cfg


def _yaw(env, i):
    w, _, _, z = env.composer_envs[i].physics.data.qpos[3:7]
    return 2.0 * math.atan2(z, w)


def test_without_noise_every_episode_starts_in_the_nominal_pose_facing_x(env_cfg):
    env = make_env(_cfg(env_cfg), seed=3)
    td = env.reset()
    nominal = np.asarray(env_cfg["robot"]["nominal_pose"])
    for i in range(8):
        assert td["proprio"][i, 7:19].numpy() == pytest.approx(nominal, abs=1e-6)
        assert _yaw(env, i) == 0.0


def test_joint_noise_is_uniform_within_its_half_width_and_differs_per_episode(env_cfg):
    env = make_env(_cfg(env_cfg, joint_pos=0.1), seed=3)
    offsets = []
    for _ in range(3):
        td = env.reset()
        offsets.append(td["proprio"][:, 7:19].numpy() - np.asarray(env_cfg["robot"]["nominal_pose"]))
    offsets = np.concatenate(offsets)  # 24 episodes x 12 joints
    assert np.abs(offsets).max() <= 0.1 + 1e-6
    assert np.abs(offsets).max() > 0.09  # U(-0.1, 0.1): 288 draws reach near the edge
    assert abs(offsets.mean()) < 0.02 and offsets.std() == pytest.approx(0.1 / math.sqrt(3), rel=0.2)
    assert len({tuple(np.round(o, 6)) for o in offsets}) == 24


def test_heading_noise_turns_the_robot_and_its_heading_reference_with_it(env_cfg):
    env = make_env(_cfg(env_cfg, base_yaw=0.3), seed=5)
    td = env.reset()
    yaws = np.array([_yaw(env, i) for i in range(8)])
    assert np.abs(yaws).max() <= 0.3 + 1e-9 and np.ptp(yaws) > 0.1
    # psi_ref = the initial heading: the heading error starts at 0 whatever the yaw
    assert td["proprio"][:, 4].abs().max().item() < 1e-5


def test_noise_is_drawn_after_the_task_so_courses_stay_those_of_the_seed(env_cfg):
    """With the same seed the stairs drawn are the same with and without initial noise."""
    plain = make_env(_cfg(env_cfg, terrain="stairs", num_envs=3), seed=11)
    noisy = make_env(_cfg(env_cfg, 0.1, 0.2, terrain="stairs", num_envs=3), seed=11)
    plain.reset(), noisy.reset()
    for a, b in zip(plain.composer_envs, noisy.composer_envs):
        assert a.task.terrain == b.task.terrain
        assert a.task.draw == b.task.draw


def test_a_config_saved_before_init_noise_existed_builds_as_without_noise(env_cfg):
    old = _cfg(env_cfg)
    del old["init_noise"]
    validate_env_config(old)  # the missing key is filled in, not an error
    assert upgrade_env_config(old)["init_noise"] == {"joint_pos": 0.0, "base_yaw": 0.0}
    torch.testing.assert_close(
        make_env(old, seed=2).reset()["proprio"], make_env(_cfg(env_cfg), seed=2).reset()["proprio"], rtol=0, atol=0
    )


@pytest.mark.parametrize(
    "key, value", [("joint_pos", -0.1), ("joint_pos", 0.8), ("base_yaw", 4.0), ("base_yaw", "small")]
)
def test_bad_init_noise_is_refused_naming_the_key(env_cfg, key, value):
    cfg = _cfg(env_cfg)
    cfg["init_noise"][key] = value
    with pytest.raises(ValueError, match=rf"env\.init_noise\.{key}="):
        validate_env_config(cfg)
