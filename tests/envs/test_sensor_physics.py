"""The ray fan inside the simulated task (Sec. II-A, Fig. 2): readings against geometry.

The robot's base is put at a known pose through plain MuJoCo (free-joint qpos, mj_forward)
and the Task's ``rays`` observable is compared with distances worked out by hand from the
paper's fan (11 rays, 60 degrees, ray 1 straight down) and the ray origin of
conf/sensor/fan11.yaml.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from omegaconf import OmegaConf

from envs_sim_helpers import quat_about, set_state
from sparsevis.config import config_dir
from sparsevis.envs.factory import make_env
from sparsevis.envs.terrain import generate_terrain

TOL = 1e-4  # m; the brief asks 1 mm, the readings are float32 metres (~1e-7)
THETA = np.radians(np.arange(11) * 60.0 / 10)  # theta_k = (k - 1) 60 deg / (N - 1), N = 11
BASE_Z = 0.45


@pytest.fixture(scope="module")
def sensor_pos():
    pos = OmegaConf.load(os.path.join(config_dir(), "sensor", "fan11.yaml"))["position"]
    return np.asarray(pos, dtype=float)


@pytest.fixture(scope="module")
def env():
    e = make_env(num_envs=1, seed=0, terrain="flat")
    yield e
    e.close()


@pytest.fixture
def sub(env):
    """(physics, task) of the sub-environment, freshly reset on flat ground."""
    env.reset()
    physics, task = env.composer_envs[0].physics, env.composer_envs[0].task
    assert task.terrain.kind == "flat"
    return physics, task


def read_rays(physics, task, **state) -> np.ndarray:
    set_state(physics, **state)
    _, rays = task.observe(physics)
    return rays.astype(np.float64)


def test_the_env_is_the_papers_fan(env, env_cfg, sensor_pos):
    s = env_cfg["sensor"]
    assert s["n_rays"] == 11 and s["fov_deg"] == 60.0
    assert np.allclose(s["position"], sensor_pos)
    assert env.n_rays == 11
    assert np.allclose(env.tasks[0]._fan.angles, THETA)


def test_level_base_on_flat_ground_reads_h_over_cos_theta(sub, sensor_pos):
    physics, task = sub
    h = BASE_Z + sensor_pos[2]  # ray origin height, level base
    rays = read_rays(physics, task, pos=(0.0, 0.0, BASE_Z))
    assert rays == pytest.approx(h / np.cos(THETA), abs=TOL)
    assert rays[0] == pytest.approx(h, abs=TOL)  # ray 1 straight down
    assert rays[-1] == pytest.approx(2 * h, abs=TOL)  # cos 60 deg = 1/2


def test_readings_follow_the_origin_height_and_not_the_yaw_or_position(sub, sensor_pos):
    physics, task = sub
    for z in (0.35, 0.55):
        rays = read_rays(physics, task, pos=(0.0, 0.0, z))
        assert rays == pytest.approx((z + sensor_pos[2]) / np.cos(THETA), abs=TOL)
    # The fan turns with the base about the vertical: on flat ground nothing changes.
    rays = read_rays(physics, task, pos=(3.0, -2.0, BASE_Z), quat=quat_about("z", 1.3))
    assert rays == pytest.approx((BASE_Z + sensor_pos[2]) / np.cos(THETA), abs=TOL)


@pytest.mark.parametrize("pitch", [0.1, -0.1])
def test_pitched_base_tilts_the_whole_fan(sub, sensor_pos, pitch):
    """A right-handed rotation by +p about +y lowers the nose (the base's +x axis points
    down). Every ray direction (sin t, 0, -cos t) turns into (sin(t - p), 0, -cos(t - p)):
    nose-down, ray k meets the ground at angle theta_k - p from the vertical (ray 1 then
    points slightly backwards); the origin (0.3, 0, 0.05) in the base frame sits at height
    z - 0.3 sin p + 0.05 cos p."""
    physics, task = sub
    quat = quat_about("y", pitch)
    rays = read_rays(physics, task, pos=(0.0, 0.0, BASE_Z), quat=quat)
    rot = physics.data.xmat[task._base_id].reshape(3, 3)
    assert np.sign(rot[2, 0]) == -np.sign(pitch)  # nose-down <=> base +x has negative world z
    x_s, _, z_s = sensor_pos
    h = BASE_Z - x_s * math.sin(pitch) + z_s * math.cos(pitch)
    assert physics.data.site_xpos[task._site_id][2] == pytest.approx(h, abs=1e-9)
    expected = h / np.cos(THETA - pitch)
    assert rays == pytest.approx(expected, abs=TOL)
    level = (BASE_Z + z_s) / np.cos(THETA)
    # nose-down shortens the forward rays (they look steeper), nose-up lengthens them
    assert np.all(np.sign(level[3:] - rays[3:]) == np.sign(pitch))


def test_rolled_base_lengthens_every_ray_by_one_over_cos_roll(sub, sensor_pos):
    """The fan lies in the sagittal plane: a roll phi about +x leaves each ray's forward
    component and scales its vertical one by cos phi, so distance = h / (cos t cos phi),
    h = z + 0.05 cos phi (the origin is on the base's x-z plane)."""
    physics, task = sub
    roll = 0.15
    rays = read_rays(physics, task, pos=(0.0, 0.0, BASE_Z), quat=quat_about("x", roll))
    h = BASE_Z + sensor_pos[2] * math.cos(roll)
    assert rays == pytest.approx(h / (np.cos(THETA) * math.cos(roll)), abs=TOL)


def test_a_15cm_step_ahead_shortens_exactly_the_rays_that_land_beyond_its_edge(sub, sensor_pos):
    physics, task = sub
    x_s, _, z_s = sensor_pos
    h, top = BASE_Z + z_s, 0.15
    edge = x_s + 0.40  # 0.4 m ahead of the ray origin: rays 8-11 land beyond it
    spec = generate_terrain("step", np.random.default_rng(0), {"height": top, "platform_length": 2.0}, start_x=edge)
    assert spec.start_x == edge and spec.height_at(edge + 0.01) == pytest.approx(top)
    flat = read_rays(physics, task, pos=(0.0, 0.0, BASE_Z))
    task._arena.apply(physics, spec)
    rays = read_rays(physics, task, pos=(0.0, 0.0, BASE_Z))

    ground_x = x_s + h * np.tan(THETA)  # where each ray meets z = 0 on flat ground
    top_x = x_s + (h - top) * np.tan(THETA)  # where it crosses the platform's height
    beyond = ground_x > edge
    on_top = top_x >= edge  # crosses z = 0.15 over the platform: hits its top face
    on_riser = beyond & ~on_top  # reaches x = edge below z = 0.15: hits the riser face
    assert beyond.tolist() == [False] * 7 + [True] * 4  # rays 8-11
    assert on_top.tolist() == [False] * 9 + [True] * 2  # rays 10, 11 on the top face
    expected = np.where(
        on_top,
        (h - top) / np.cos(THETA),
        np.where(on_riser, (edge - x_s) / np.maximum(np.sin(THETA), 1e-12), h / np.cos(THETA)),
    )
    assert rays == pytest.approx(expected, abs=TOL)
    changed = np.abs(rays - flat) > TOL
    assert changed.tolist() == beyond.tolist()  # the others are unchanged
    assert np.all(rays[beyond] < flat[beyond])  # and those shorten

    # The same step built by the task itself (its own sampler and terrain config).
    task._arena.apply(physics, task.terrain)  # back to the episode's flat ground
    rays = read_rays(physics, task, pos=(0.0, 0.0, BASE_Z))
    assert rays == pytest.approx(flat, abs=TOL)


def test_the_task_builds_the_step_its_terrain_config_asks_for(env_cfg, sensor_pos):
    """Drive the step through make_env: terrain config with a fixed start_x and height."""
    cfg = {k: (dict(v) if isinstance(v, dict) else v) for k, v in env_cfg.items()}
    cfg["terrain"] = dict(cfg["terrain"], start_x=0.7, step={"height": 0.15, "platform_length": 2.0})
    env = make_env(cfg, num_envs=1, seed=1, terrain="step")
    try:
        env.reset()
        physics, task = env.composer_envs[0].physics, env.composer_envs[0].task
        assert task.terrain.kind == "step" and task.terrain.start_x == 0.7
        assert task.terrain.params["height"] == pytest.approx(0.15)
        rays = read_rays(physics, task, pos=(0.0, 0.0, BASE_Z))
        h = BASE_Z + sensor_pos[2]
        assert rays[-1] == pytest.approx((h - 0.15) / math.cos(THETA[-1]), abs=TOL)  # platform top
        assert rays[8] == pytest.approx((0.7 - sensor_pos[0]) / math.sin(THETA[8]), abs=TOL)  # riser
        assert rays[:7] == pytest.approx(h / np.cos(THETA[:7]), abs=TOL)  # ground before the edge
    finally:
        env.close()


def test_rays_that_leave_the_ground_plane_read_inf(sub, env_cfg, sensor_pos):
    physics, task = sub
    x_half = env_cfg["terrain"]["ground_size"][0]
    # Near the end of the ground plane the far rays land beyond it and meet nothing.
    x = x_half - sensor_pos[0] - 0.3
    rays = read_rays(physics, task, pos=(x, 0.0, BASE_Z))
    h = BASE_Z + sensor_pos[2]
    lands_on_plane = sensor_pos[0] + x + h * np.tan(THETA) <= x_half
    assert lands_on_plane[0] and not lands_on_plane[-1]
    assert rays[lands_on_plane] == pytest.approx(h / np.cos(THETA[lands_on_plane]), abs=TOL)
    assert np.all(np.isposinf(rays[~lands_on_plane]))


def test_rays_longer_than_max_distance_read_inf(sub, env_cfg, sensor_pos):
    """sensors.py: 'a ray that meets no terrain within max_distance reports NO_HIT (+inf)'."""
    physics, task = sub
    z = 14.0
    rays = read_rays(physics, task, pos=(0.0, 0.0, z))
    dist = (z + sensor_pos[2]) / np.cos(THETA)
    within = dist <= env_cfg["sensor"]["max_distance"]  # 20 m: rays 1-8 hit, 9-11 do not
    assert within.tolist() == [True] * 8 + [False] * 3
    assert rays[within] == pytest.approx(dist[within], abs=TOL)
    assert np.all(np.isposinf(rays[~within]))
