"""The Warp backend's pure functions against the CPU code they mirror (no Warp needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from dm_control import mjcf

from sparsevis.envs import rewards
from sparsevis.envs.measurement import euler_from_matrix, heading_frame
from sparsevis.envs.terrain import DEFAULT_CONFIG, TERRAIN_KINDS, TerrainArena, generate_terrain_from_config
from sparsevis.envs.warp import measure as M
from sparsevis.envs.warp.terrain import max_top, pool_fields, surface_height, surface_sections

KINDS = [k for k in TERRAIN_KINDS if k != "flat"]


def _specs(kind, n, seed=0):
    rng = np.random.default_rng(seed)
    return [generate_terrain_from_config(kind, rng, DEFAULT_CONFIG) for _ in range(n)]


@pytest.mark.parametrize("kind", TERRAIN_KINDS)
def test_surface_height_equals_height_at(kind):
    specs = _specs(kind, 3)
    B = DEFAULT_CONFIG["max_boxes"]
    sec = [surface_sections(s, B) for s in specs]
    stack = {k: torch.as_tensor(np.stack([s[k] for s in sec])) for k in sec[0]}
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-1, 8, (3, 200)), rng.uniform(-1.5, 1.5, (3, 200))
    got = surface_height(
        torch.as_tensor(x), torch.as_tensor(y), stack["corners"], stack["yc"], stack["hy"], stack["valid"]
    ).numpy()
    for i, s in enumerate(specs):
        np.testing.assert_allclose(got[i], s.height_at(x[i], y[i]), atol=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_pool_fields_equal_arena_apply(kind):
    """The per-world rows hold what ``TerrainArena.apply`` writes into a compiled model."""
    arena = TerrainArena.from_config(DEFAULT_CONFIG)
    physics = mjcf.Physics.from_mjcf_model(arena.mjcf_model)
    spec = _specs(kind, 1, seed=4)[0]
    arena.apply(physics, spec)
    ids = physics.bind(arena.box_geoms).element_id
    m, d = physics.model.ptr, physics.data.ptr
    f = pool_fields(spec, arena.max_boxes)
    np.testing.assert_array_equal(f["pos"], m.geom_pos[ids])
    np.testing.assert_array_equal(f["quat"], m.geom_quat[ids])
    np.testing.assert_array_equal(f["size"], m.geom_size[ids])
    np.testing.assert_allclose(f["rbound"], m.geom_rbound[ids], rtol=1e-15)
    np.testing.assert_array_equal(f["aabb"].reshape(-1, 6), m.geom_aabb[ids])
    np.testing.assert_allclose(f["xmat"].reshape(-1, 9), d.geom_xmat[ids], atol=1e-15)
    assert max_top(spec) >= spec.height_at(np.linspace(-1, 10, 500)).max() - 1e-12


def test_reward_terms_on_tensors_equal_numpy():
    rng = np.random.default_rng(0)
    n = 7
    s = {
        "torque": rng.normal(0, 20, (n, 12)),
        "qvel": rng.normal(0, 3, (n, 12)),
        "roll": rng.normal(0, 0.2, n),
        "pitch": rng.normal(0, 0.2, n),
        "v_ref": rng.uniform(-0.7, 0.7, (n, 2)),
        "v_heading": rng.normal(0, 0.5, (n, 2)),
        "yaw_error": rng.uniform(-6, 6, n),
        "collision_count": rng.integers(0, 3, n).astype(float),
        "swing": rng.uniform(0, 1, (n, 4)),
        "first_contact": rng.random((n, 4)) < 0.5,
        "base_height": rng.uniform(0.2, 0.6, n),  # both sides of the 0.45 m target
        "hip_height": rng.uniform(0.2, 0.6, (n, 4)),
        "stumbled": (rng.random(n) < 0.5).astype(float),
        "foot_clearance": rng.uniform(-0.01, 0.3, (n, 4)),  # both sides of the 0.1 m target
        "foot_speed": rng.uniform(0, 2, (n, 4)),
    }
    s["v_ref"][0] = 0.0  # a standing command: v_ref_min's floor
    coeffs = {
        "c_tau": -1e-4,
        "c_qdot": -1e-4,
        "c_orient": -0.05,
        "c_v": 1.0,
        "c_psi": -5.0,
        "psi_clip": 0.3,
        "v_ref_min": 0.15,
        "c_collision": -1.0,
        "c_feet_air_time": 2.0,
        "feet_air_time_threshold": 0.5,
        "feet_air_time_min_command": 0.1,
        "c_base_height": -20.0,
        "base_height_target": 0.45,
        "c_hip_height": -20.0,
        "hip_height_target": 0.45,
        "c_feet_stumble": -1.0,
        "c_feet_clearance": -0.5,
        "feet_clearance_target": 0.1,
    }
    st = {k: torch.as_tensor(v) for k, v in s.items()}
    for name, fn in rewards.REWARD_TERMS.items():
        np.testing.assert_allclose(fn(st, coeffs).numpy(), fn(s, coeffs), rtol=1e-12, atol=1e-15, err_msg=name)
    air, last, contact = rng.uniform(0, 0.5, (n, 4)), rng.random((n, 4)) < 0.5, rng.random((n, 4)) < 0.5
    for a, b in zip(
        rewards.feet_air_time_step(torch.as_tensor(air), torch.as_tensor(last), torch.as_tensor(contact), 0.01),
        rewards.feet_air_time_step(air, last, contact, 0.01),
    ):
        np.testing.assert_allclose(a.numpy(), b)
    assert isinstance(rewards.wrap_angle(4.0), float)


def test_frames_equal_task():
    rng = np.random.default_rng(2)
    q = rng.normal(size=(20, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    from sparsevis.envs.warp.terrain import quat_to_mat

    rot = quat_to_mat(q)
    for a, b in zip(M.euler_from_matrix(torch.as_tensor(rot)), euler_from_matrix(rot)):
        np.testing.assert_allclose(a.numpy(), b, atol=1e-12)
    v, yaw = rng.normal(size=(20, 3)), rng.uniform(-math.pi, math.pi, 20)
    np.testing.assert_allclose(
        M.heading_frame(torch.as_tensor(v), torch.as_tensor(yaw)).numpy(), heading_frame(v, yaw), atol=1e-12
    )


def test_contact_counts_per_world():
    """Distinct slots per world from a flat contact list; inactive entries and non-terrain
    pairs do not count (``rewards.penalised_contact_count``'s rule, per world)."""
    is_terrain = torch.tensor([True, True, False, False, False])
    slot = torch.tensor([-1, -1, 0, 0, 1])  # geoms 2 and 3 on body slot 0, geom 4 on slot 1
    geom = torch.tensor([[0, 2], [3, 1], [4, 0], [2, 4], [0, 4]], dtype=torch.int32)
    worldid = torch.tensor([0, 0, 1, 1, 0], dtype=torch.int32)
    active = torch.tensor([True, True, True, True, False])
    got = M.contact_counts(geom, worldid, active, slot, is_terrain, 2, 2)
    assert got.tolist() == [[True, False], [False, True]]
    fatal = torch.zeros(5, 5, dtype=torch.bool)
    fatal[0, 4] = fatal[4, 0] = True
    assert M.fatal_contacts(geom, worldid, active, fatal, 2).tolist() == [False, True]
