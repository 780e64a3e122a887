"""legged_gym's stumble cost (``env.reward.c_feet_stumble``, not the paper's): a foot whose
terrain contact is mostly horizontal, a toe against a riser face, costs c per control step.
The test is legged_gym's |F_xy| > 5 |F_z| on the contact normal; a walking policy never
meets it on flat ground and meets it on high risers."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
from torchrl.envs import TransformedEnv

import sparsevis
from sparsevis.envs import make_env, rewards
from sparsevis.envs.factory import default_env_config, validate_env_config
from sparsevis.transforms import sensor_pipeline


def test_the_stumble_test_is_legged_gyms_ratio_on_either_side_of_five():
    normals = np.array([[0, 0, 1], [1, 0, 0], [0, -1, 0], [5, 0, 1], [5.01, 0, 1], [3, 4, -0.99]], dtype=float)
    expected = [False, True, True, False, True, True]  # |n_xy| = 5 |n_z| exactly is not a stumble
    assert rewards.is_stumble(normals).tolist() == expected
    assert rewards.is_stumble(torch.as_tensor(normals)).tolist() == expected
    assert rewards.feet_stumble_reward(np.array([0.0, 1.0]), -1.0).tolist() == [0.0, -1.0]


def _stumble_share(terrain: str, riser=None, cost: float = -1.0, steps: int = 250) -> tuple[float, set]:
    cfg = copy.deepcopy(default_env_config())
    cfg["reward"]["c_feet_stumble"] = cost
    cfg["task"]["terrain"], cfg["task"]["vx"] = terrain, 0.6
    if riser is not None:
        cfg["terrain"]["stairs"]["riser"] = riser
    policy = sparsevis.load_policy("anymal_b_delta")
    env = TransformedEnv(make_env(cfg, num_envs=2, seed=1), sensor_pipeline())
    try:
        td, values = env.reset(), []
        for _ in range(steps):
            td = env.step(policy.act(td))
            values.append(td["next", "reward_terms", "feet_stumble"].flatten().numpy().copy())
            td = td["next"]
    finally:
        env.close()
    v = np.concatenate(values)
    return float((v != 0).mean()), set(np.unique(v).tolist())


def test_a_walk_on_flat_ground_never_stumbles_and_high_risers_do():
    flat, _ = _stumble_share("flat")
    stairs, values = _stumble_share("stairs", riser=[0.17, 0.20])
    assert flat == 0.0
    assert stairs > 0.0 and values == {0.0, -1.0}  # the shipped policy stubs 17-20 cm edges (scripts/stairs_gait.py)


def test_the_paper_reward_charges_no_stumble_and_a_positive_cost_is_refused():
    share, values = _stumble_share("stairs", riser=[0.17, 0.20], cost=0.0, steps=120)
    assert share == 0.0 and values == {0.0}
    cfg = copy.deepcopy(default_env_config())
    cfg["reward"]["c_feet_stumble"] = 1.0
    with pytest.raises(ValueError, match=r"env\.reward\.c_feet_stumble=1\.0 must be <= 0"):
        validate_env_config(cfg)
