"""``env.backend`` picks the simulator behind ``make_env``: the same config and seed give the
CPU env or the Warp env, with the same specs."""

from __future__ import annotations

import pytest

from _extras import need
from sparsevis.envs import make_env
from sparsevis.envs.factory import default_env_config, validate_env_config


def test_the_default_backend_is_c_mujoco_and_an_unknown_one_is_refused_naming_it():
    assert default_env_config()["backend"] == "mujoco"
    cfg = default_env_config()
    cfg["backend"] = "physx"
    with pytest.raises(ValueError, match=r"env.backend='physx' must be one of \['mujoco', 'warp'\]"):
        validate_env_config(cfg)


@pytest.mark.slow
def test_make_env_with_the_warp_backend_builds_the_warp_env_with_the_cpu_envs_specs():
    need("mujoco_warp")
    from sparsevis.envs.batched import LocomotionEnv
    from sparsevis.envs.warp import WarpLocomotionEnv

    cpu = make_env(num_envs=2, seed=1, terrain="stairs")
    warp = make_env(num_envs=2, seed=1, terrain="stairs", backend="warp", device="cpu")
    try:
        assert isinstance(cpu, LocomotionEnv) and isinstance(warp, WarpLocomotionEnv)
        assert warp.observation_spec == cpu.observation_spec
        # the same seed draws the same first episodes in both (world i is sub-env i)
        assert warp.reset()["task", "command"].tolist() == cpu.reset()["task", "command"].tolist()
    finally:
        cpu.close(), warp.close()


@pytest.mark.parametrize("key, option", [("c_base_height", "sinking"), ("c_hip_height", "hips")])
def test_the_warp_env_refuses_the_costs_that_read_the_ground_under_the_hips_before_any_work(key, option):
    """Built directly from a config of backend mujoco: the terrain query under the hips has no
    Warp version yet, so the env (its config set to backend=warp, held to EnvConfig's
    relations) refuses the two costs that need it, naming the key and value."""
    need("mujoco_warp")
    from sparsevis.envs.warp import WarpLocomotionEnv

    cfg = default_env_config()
    cfg["reward"][key] = -20.0
    with pytest.raises(ValueError, match=rf"^env\.reward\.{key}=-20\.0 \(\+base_height={option}\) is not"):
        WarpLocomotionEnv(cfg, num_envs=1, seed=0, device="cpu")


@pytest.mark.parametrize(
    "key, option", [("c_feet_stumble", r"feet_stumble=legged_gym"), ("c_feet_clearance", r"feet_clearance=swing")]
)
def test_the_warp_env_refuses_the_foot_terrain_costs_before_any_work(key, option):
    need("mujoco_warp")
    from sparsevis.envs.warp import WarpLocomotionEnv

    cfg = default_env_config()
    cfg["reward"][key] = -1.0
    with pytest.raises(ValueError, match=rf"^env\.reward\.{key}=-1\.0 \(\+{option}\) is not"):
        WarpLocomotionEnv(cfg, num_envs=1, seed=0, device="cpu")


def test_the_warp_env_refuses_the_privileged_observation_before_any_work():
    """The same relation of EnvConfig on both ways in: a config of backend=warp, and the Warp
    env built directly from a config of backend mujoco."""
    cfg = {**default_env_config(), "backend": "warp", "privileged_obs": True}
    message = (
        r"^env\.privileged_obs=true \(the asymmetric critic, \+critic=privileged\) is not implemented on "
        r"env\.backend=warp; allowed there: false$"
    )
    with pytest.raises(ValueError, match=message):
        validate_env_config(cfg)
    validate_env_config({**cfg, "backend": "mujoco"})  # the CPU env has it
    need("mujoco_warp")
    from sparsevis.envs.warp import WarpLocomotionEnv

    with pytest.raises(ValueError, match=message):
        WarpLocomotionEnv({**cfg, "backend": "mujoco"}, num_envs=1, seed=0, device="cpu")
