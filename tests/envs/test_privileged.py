"""The privileged terrain features of the asymmetric critic (an A/B candidate, not the
paper's): what they measure on known terrain, and that the paper's env has none."""

import numpy as np
import pytest

from sparsevis.config import compose, to_container
from sparsevis.envs import make_env
from sparsevis.envs.factory import default_env_config, validate_env_config
from sparsevis.envs.privileged import PRIVILEGED_DIM, SCAN_X, privileged_features
from sparsevis.envs.terrain import generate_terrain_from_config


def test_on_flat_ground_the_scan_is_minus_the_base_height_and_clearances_are_foot_heights():
    terrain = generate_terrain_from_config("flat", np.random.default_rng(0), default_env_config()["terrain"])
    feet = np.array([[0.3, 0.2, 0.05], [0.3, -0.2, 0.031], [-0.3, 0.2, 0.10], [-0.3, -0.2, 0.031]])
    f = privileged_features(terrain, (1.0, 2.0, 0.46), 0.7, feet, 0.031, float("nan"))
    assert f.shape == (PRIVILEGED_DIM,) == (len(SCAN_X) + 5,)
    assert f[: len(SCAN_X)] == pytest.approx(np.full(len(SCAN_X), -0.46))
    assert f[len(SCAN_X) : -1] == pytest.approx([0.019, 0.0, 0.069, 0.0])  # sphere bottom above ground
    assert f[-1] == 0.0  # no obstacle


@pytest.mark.parametrize("yaw", [0.0, np.pi])
def test_the_scan_sees_a_step_up_ahead_and_from_its_top_facing_back_the_drop_ahead(yaw):
    cfg = default_env_config()["terrain"]
    terrain = generate_terrain_from_config("step", np.random.default_rng(3), cfg)
    h, x0 = terrain.params["height"], terrain.start_x
    base = np.array([x0 - 0.5 if yaw == 0.0 else x0 + 0.5, 0.0, 0.5])
    feet = np.tile(base, (4, 1)) - [0, 0, 0.45]
    f = privileged_features(terrain, base, yaw, feet, 0.031, h)
    scan = f[: len(SCAN_X)]
    # yaw 0, 0.5 m before the edge: the step's top from 0.5 m ahead on; yaw pi, on the step
    # 0.5 m past the edge facing back: the top up to 0.5 m ahead, the ground beyond
    on_step = SCAN_X > 0.5 if yaw == 0.0 else SCAN_X < 0.5
    edge = np.isclose(np.abs(SCAN_X), 0.5)
    assert scan[on_step & ~edge] == pytest.approx(h - 0.5)
    assert scan[~on_step & ~edge] == pytest.approx(-0.5)
    assert f[-1] == h


def test_the_paper_env_has_no_privileged_observation_and_the_conf_group_turns_it_on():
    env = make_env(num_envs=1, seed=0)
    assert "privileged" not in env.observation_spec.keys()
    env.close()
    cfg = to_container(compose("train", ["+critic=privileged"]))
    assert cfg["env"]["privileged_obs"] is True
    assert cfg["policy"]["critic_obs_keys"] == ["proprio", "rays", "privileged"]
    assert cfg["policy"]["obs_keys"] == ["proprio", "rays"]  # the policy reads the paper's sensors only
    validate_env_config(cfg["env"])
    bad = default_env_config()
    bad["privileged_obs"] = "maybe"  # the schema's bool (OmegaConf reads "yes" as true)
    with pytest.raises(ValueError, match="env.privileged_obs='maybe': Value 'maybe' is not a valid bool"):
        validate_env_config(bad)


def test_the_features_follow_the_robot_onto_the_stairs():
    """A robot carried up the stairs by hand: over the first tread the scan under the base
    reads the riser, and the spec holds the values."""
    cfg = default_env_config()
    cfg["privileged_obs"] = True
    env = make_env(cfg, num_envs=1, seed=1, terrain="stairs", vx=0.5)
    td = env.reset()
    task = env.tasks[0]
    assert td["privileged"].shape == (1, PRIVILEGED_DIM)
    riser = task.terrain.params["riser"]
    assert td["privileged"][0, -1].item() == pytest.approx(riser, abs=1e-6)
    base_z = float(task.state["base_pos"][2])
    behind = SCAN_X < -0.2
    assert td["privileged"][0, : len(SCAN_X)][behind].numpy() == pytest.approx(-base_z, abs=1e-5)
    env.close()
