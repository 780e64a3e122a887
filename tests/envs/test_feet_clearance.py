"""A cost on feet that travel low (``env.reward.c_feet_clearance``, not the paper's): each foot
pays for its lowest point's deficit below ``feet_clearance_target`` above the terrain under it,
weighted by ``tanh(2 |v_xy|)`` of its horizontal speed, so a foot at rest pays nothing."""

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


#: How far a foot sphere's lowest point sinks below the surface it stands on (m): MuJoCo's
#: soft contacts under the robot's weight.
SINK = 0.03


def test_a_foot_at_rest_or_above_the_target_pays_nothing_and_a_fast_low_one_its_deficit():
    clearance = np.array([[0.0, 0.0, 0.1, 0.25], [0.04, 0.04, 0.04, 0.04]])
    speed = np.array([[0.0, 5.0, 5.0, 5.0], [5.0, 0.0, 0.0, 0.0]])
    got = rewards.feet_clearance_reward(clearance, speed, -2.0, 0.1)
    # row 0: at rest; 0.1 m deficit at ~tanh(10) = 1; at the target; above it
    assert got == pytest.approx([-2.0 * 0.1 * np.tanh(10.0), -2.0 * 0.06 * np.tanh(10.0)])
    tensors = rewards.feet_clearance_reward(torch.as_tensor(clearance), torch.as_tensor(speed), -2.0, 0.1)
    np.testing.assert_allclose(tensors.numpy(), got, rtol=1e-12)


def _walk(terrain: str, vx: float, cost: float = -1.0, riser=None, steps: int = 200, policy=None):
    cfg = copy.deepcopy(default_env_config())
    cfg["reward"]["c_feet_clearance"] = cost
    cfg["task"]["terrain"], cfg["task"]["vx"] = terrain, vx
    if riser is not None:
        cfg["terrain"]["stairs"]["riser"] = riser
    act = (policy or sparsevis.load_policy("anymal_b_delta")).act
    env = TransformedEnv(make_env(cfg, num_envs=1, seed=4), sensor_pipeline())
    task = env.base_env.tasks[0]
    terms, clearance, foot_z = [], [], []
    try:
        td = env.reset()
        for _ in range(steps):
            td = env.step(act(td))
            terms.append(td["next", "reward_terms", "feet_clearance"].item())
            clearance.append(np.array(task.state["foot_clearance"]))
            foot_z.append(task.foot_positions()[:, 2] - task.foot_radius)
            assert not td["next", "terminated"].any(), "the robot fell"
            if td["next", "done"].any():  # the course's goal or the time limit
                break
            td = td["next"]
    finally:
        env.close()
    return np.array(terms), np.array(clearance), np.array(foot_z)


class _Stand:
    """Zero actions: the PD targets at the nominal pose, four feet at rest."""

    @staticmethod
    def act(td):
        return td.set("action", torch.zeros(td["proprio"].shape[:-1] + (12,)))


def test_feet_at_rest_pay_nothing_walking_ones_pay():
    standing, clearance, _ = _walk("flat", 0.0, steps=100, policy=_Stand)
    walking, _, _ = _walk("flat", 0.6, steps=100)
    # four feet on the ground: their lowest points on it, up to MuJoCo's soft-contact sinking
    # (0.5-2 cm under the robot's weight)
    assert np.abs(clearance[-20:]).max() < SINK
    assert np.abs(standing[-20:]).max() < 5e-3  # the soft PD sways the body by millimetres
    assert walking[-50:].mean() < -0.05  # swings travel below 0.1 m for part of their way


def test_clearance_is_measured_over_the_tread_under_the_foot_not_the_floor():
    _, clearance, foot_z = _walk("stairs", 0.6, riser=[0.09, 0.10], steps=600)
    on_treads = foot_z.min(axis=0) < SINK, foot_z.max(axis=0) > 0.18  # each foot from the floor to a tread 2 risers up
    assert all(on_treads[0]) and all(on_treads[1])
    high = foot_z > 0.18
    # a foot up there comes down on a tread: its lowest clearance is within centimetres of 0 (a
    # touchdown sinks deeper than standing does), not its 0.18+ m over the floor
    assert np.abs(np.where(high, clearance, np.inf).min(axis=0)).max() < 0.05


def test_the_paper_reward_charges_nothing_and_a_positive_cost_is_refused():
    terms, _, _ = _walk("flat", 0.6, cost=0.0, steps=30)
    assert not terms.any()
    cfg = copy.deepcopy(default_env_config())
    cfg["reward"]["c_feet_clearance"] = 1.0
    with pytest.raises(ValueError, match=r"env\.reward\.c_feet_clearance=1\.0 must be <= 0"):
        validate_env_config(cfg)
