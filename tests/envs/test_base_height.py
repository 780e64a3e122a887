"""A cost on a sinking base (an A/B candidate, not the paper's): c min(h - target, 0)^2, h the
base height above the mean ground under the four hips."""

import numpy as np
import pytest
import torch

from sparsevis.config import compose, to_container
from sparsevis.envs import make_env, rewards
from sparsevis.envs.factory import default_env_config, upgrade_env_config, validate_env_config


def test_only_a_base_below_the_target_pays_and_it_pays_the_square_of_the_deficit():
    h = np.array([0.60, 0.45, 0.40, 0.30])
    assert rewards.base_height_reward(h, -20.0, 0.45) == pytest.approx([0.0, 0.0, -20 * 0.05**2, -20 * 0.15**2])
    assert torch.allclose(
        rewards.base_height_reward(torch.tensor(h), -20.0, 0.45),
        torch.tensor([0.0, 0.0, -0.05, -0.45], dtype=torch.float64),
    )
    assert np.all(rewards.base_height_reward(h, 0.0, 0.45) == 0.0)


def test_the_term_is_off_in_the_paper_and_the_conf_group_sets_it():
    assert default_env_config()["reward"]["c_base_height"] == 0.0
    env = to_container(compose("train", ["+base_height=sinking"]))["env"]
    assert env["reward"]["c_base_height"] == -20.0 and env["reward"]["base_height_target"] == 0.45
    validate_env_config(env)
    old = default_env_config()
    for key in ("c_base_height", "base_height_target"):
        del old["reward"][key]
    assert upgrade_env_config(old)["reward"]["c_base_height"] == 0.0  # a saved policy keeps its reward


@pytest.mark.parametrize(
    "change, message",
    [
        ({"c_base_height": 1.0}, "c_base_height=1.0 must be <= 0"),
        ({"base_height_target": 0.0}, "base_height_target=0.0 must be > 0 m"),
    ],
)
def test_a_bad_base_height_config_is_refused_naming_the_value(change, message):
    cfg = default_env_config()
    cfg["reward"] = {**cfg["reward"], **change}
    with pytest.raises(ValueError, match=message):
        validate_env_config(cfg)


def test_the_ground_is_the_mean_height_under_the_hips_on_a_stairs_course():
    """First riser 0.15 m ahead of the spawn: the fore hips (x = +0.34 m) stand over the first
    tread (4 cm), the hind hips over the ground, so the ground under the hips is at 2 cm and a
    target 0.1 m above the base (out of reach) charges c (h - target)^2 with h = z - 0.02."""
    cfg = default_env_config()
    cfg["reward"] = {**cfg["reward"], "c_base_height": -20.0}
    cfg["terrain"]["start_x"] = 0.15
    cfg["terrain"]["stairs"] = {**cfg["terrain"]["stairs"], "riser": 0.04}
    env = make_env(cfg, num_envs=1, seed=0, terrain="stairs", vx=0.0)
    env.reset()
    td = env.step(env.reset().set("action", env.action_spec.zero()))["next"]
    task = env.tasks[0]
    hips = task._d.xpos[task._height_bodies[1:]]
    assert np.all(hips[:2, 0] > 0.15) and np.all(hips[2:, 0] < 0.15)  # LF, RF over the tread; LH, RH not
    z = float(task._d.qpos[2])
    h = z - 0.02
    target = cfg["reward"]["base_height_target"]
    assert z > target - 0.1  # standing, not fallen
    expected = -20.0 * min(h - target, 0.0) ** 2
    assert td["reward_terms", "base_height"].item() == pytest.approx(expected, abs=1e-6)
    env.close()


def test_the_warp_backend_refuses_the_term_before_any_work():
    """A relation of the train schema: refused at composition, and in a config handed to
    ``check_config`` (a saved one, edited by hand)."""
    from sparsevis.training.checks import check_config

    message = (
        r"^env\.reward\.c_base_height=-20\.0 \(\+base_height=sinking\) is not implemented on "
        r"env\.backend=warp; allowed there: 0$"
    )
    with pytest.raises(ValueError, match=message):
        compose("train", ["+base_height=sinking", "env.backend=warp", "collector.workers=1"])
    cfg = to_container(compose("train", ["env.backend=warp", "collector.workers=1"]))
    cfg["env"]["reward"]["c_base_height"] = -20.0
    with pytest.raises(ValueError, match=message):
        check_config(cfg)


# ----------------------------------------------------------------- each hip (+base_height=hips)


def test_each_hip_below_the_target_pays_the_square_of_its_own_deficit():
    h = np.array([[0.60, 0.45, 0.40, 0.30], [0.50, 0.50, 0.50, 0.50]])
    expected = [-20 * (0.05**2 + 0.15**2), 0.0]
    assert rewards.hip_height_reward(h, -20.0, 0.45) == pytest.approx(expected)
    assert torch.allclose(
        rewards.hip_height_reward(torch.tensor(h), -20.0, 0.45), torch.tensor(expected, dtype=torch.float64)
    )
    assert np.all(rewards.hip_height_reward(h, 0.0, 0.45) == 0.0)


def test_the_hips_option_sets_only_the_hip_cost_and_is_checked():
    assert default_env_config()["reward"]["c_hip_height"] == 0.0
    env = to_container(compose("train", ["+base_height=hips"]))["env"]
    assert env["reward"]["c_hip_height"] == -20.0 and env["reward"]["hip_height_target"] == 0.45
    assert env["reward"]["c_base_height"] == 0.0
    validate_env_config(env)
    cfg = default_env_config()
    cfg["reward"] = {**cfg["reward"], "c_hip_height": 1.0}
    with pytest.raises(ValueError, match="c_hip_height=1.0 must be <= 0"):
        validate_env_config(cfg)
    with pytest.raises(
        ValueError, match=r"c_hip_height=-20\.0 \(\+base_height=hips\) is not implemented on env\.backend=warp"
    ):
        compose("train", ["+base_height=hips", "env.backend=warp", "collector.workers=1"])


def test_a_fore_hip_over_a_tread_is_measured_from_the_tread_not_from_the_mean_ground():
    """First riser 0.15 m ahead: the fore hips stand over the first tread (4 cm), the hind hips
    over the ground. Each hip's height is its own z less the ground under it, so with a target
    out of reach the fore hips pay for 4 cm more deficit than the hind ones."""
    cfg = default_env_config()
    cfg["reward"] = {**cfg["reward"], "c_hip_height": -20.0, "hip_height_target": 0.9}
    cfg["terrain"]["start_x"] = 0.15
    cfg["terrain"]["stairs"] = {**cfg["terrain"]["stairs"], "riser": 0.04}
    env = make_env(cfg, num_envs=1, seed=0, terrain="stairs", vx=0.0)
    td = env.step(env.reset().set("action", env.action_spec.zero()))["next"]
    task = env.tasks[0]
    hips = task._d.xpos[task._height_bodies[1:]]
    assert np.all(hips[:2, 0] > 0.15) and np.all(hips[2:, 0] < 0.15)  # LF, RF over the tread; LH, RH not
    heights = hips[:, 2] - np.array([0.04, 0.04, 0.0, 0.0])
    assert np.all(heights > 0.3)  # standing, not fallen
    expected = -20.0 * float(np.sum(np.minimum(heights - 0.9, 0.0) ** 2))
    assert td["reward_terms", "hip_height"].item() == pytest.approx(expected, abs=1e-6)
    assert td["reward_terms", "base_height"].item() == 0.0  # the mean-ground cost stays off
    env.close()
