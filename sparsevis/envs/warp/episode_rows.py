"""New episodes for some worlds of a ``WarpLocomotionEnv``: each world's host side
(``episodes.WorldEpisodes``) draws the episode as the Task would, then every field goes to
the device in one copy: the terrain pool's model rows and static poses (``terrain.py``), the
robot's initial state and PD targets, the episode's references and surface sections, and
what the task info reports (terrain, level, levels, obstacle height, goal, command)."""

from __future__ import annotations

import math

import numpy as np
import torch

from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.envs.warp.terrain import max_top, pool_fields, surface_sections

_TERRAIN_INDEX = {kind: k for k, kind in enumerate(TERRAIN_KINDS)}


def write_episodes(env, idx: np.ndarray) -> None:
    """New episodes for worlds ``idx``: draws on the host, then one copy per field."""
    v, st, out = env._v, env._st, env._out
    k = len(idx)
    B = env._max_boxes
    pos, quat, size = np.empty((k, B, 3)), np.empty((k, B, 4)), np.empty((k, B, 3))
    rbound, aabb, xmat = np.empty((k, B)), np.empty((k, B, 2, 3)), np.empty((k, B, 3, 3))
    corners, yc, hy, valid = np.empty((k, B, 4, 2)), np.empty((k, B)), np.empty((k, B)), np.empty((k, B), bool)
    qpos = np.empty((k, 7 + len(env._joint_qpos)))
    v_ref, yaw_ref, yaw_lead, goal_x, top = (np.empty((k, 2)), np.empty(k), np.empty(k), np.empty(k), np.empty(k))
    terrain, level, levels, obstacle = (
        np.empty(k, np.int64),
        np.empty(k, np.int64),
        np.empty((k, len(TERRAIN_KINDS)), np.int64),
        np.empty(k),
    )
    from sparsevis.envs.task import OBSTACLE_HEIGHT_PARAM

    for j, i in enumerate(idx):
        ep = env._worlds[i].new_episode()
        f = pool_fields(ep.terrain, B)
        pos[j], quat[j], size[j], rbound[j], aabb[j], xmat[j] = (
            f["pos"],
            f["quat"],
            f["size"],
            f["rbound"],
            f["aabb"],
            f["xmat"],
        )
        sec = surface_sections(ep.terrain, B)
        corners[j], yc[j], hy[j], valid[j] = sec["corners"], sec["yc"], sec["hy"], sec["valid"]
        yaw = ep.yaw
        qpos[j, :7] = (0.0, 0.0, env._spawn_height, math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        qpos[j, 7:] = ep.joints
        d = ep.draw
        v_ref[j] = (d.vx, d.vy)
        yaw_lead[j] = d.yaw_lead or 0.0
        yaw_ref[j] = yaw + d.yaw_ref if d.yaw_lead is None else math.nan
        goal_x[j], top[j] = ep.goal_x, max_top(ep.terrain)
        terrain[j], level[j] = _TERRAIN_INDEX[d.terrain], ep.level
        levels[j] = env._worlds[i].levels_vector(len(TERRAIN_KINDS))
        name = OBSTACLE_HEIGHT_PARAM.get(ep.terrain.kind)
        obstacle[j] = float(ep.terrain.params.get(name, math.nan)) if name else math.nan
    dev = env.device
    it = torch.as_tensor(idx, dtype=torch.long, device=dev)
    f32 = lambda a: torch.as_tensor(a, dtype=torch.float32, device=dev)  # noqa: E731
    pool = env._pool_t
    # model rows (world, pool geom): MJWarp's batched geom fields
    for name, value in (
        ("geom_pos", pos),
        ("geom_quat", quat),
        ("geom_size", size),
        ("geom_rbound", rbound),
        ("geom_aabb", aabb),
    ):
        v[name][it[:, None], pool[None, :]] = f32(value)
    # static geoms' poses are MJWarp's make_data-time values: written here
    v["geom_xpos"][it[:, None], pool[None, :]] = f32(pos)
    v["geom_xmat"][it[:, None], pool[None, :]] = f32(xmat)
    q_free = torch.arange(env._q0, env._q0 + 7, device=dev)
    v["qpos"][it[:, None], q_free[None]] = f32(qpos[:, :7])
    v["qpos"][it[:, None], env._joint_qpos[None]] = f32(qpos[:, 7:])
    v["ctrl"][it[:, None], env._act_ids[None]] = env._nominal
    for key, value in (
        ("v_ref", v_ref),
        ("yaw_ref", yaw_ref),
        ("yaw_lead", yaw_lead),
        ("goal_x", goal_x),
        ("max_top", top),
        ("corners", corners),
        ("yc", yc),
        ("hy", hy),
    ):
        st[key][it] = f32(value)
    st["valid"][it] = torch.as_tensor(valid, device=dev)
    for key in ("air_time", "last_foot_contact", "reached", "fallen", "steps"):
        st[key][it] = 0
    out["terrain"][it, 0] = torch.as_tensor(terrain, device=dev)
    out["level"][it, 0] = torch.as_tensor(level, device=dev)
    out["levels"][it] = torch.as_tensor(levels, device=dev)
    out["obstacle_height"][it, 0] = f32(obstacle)
    out["goal_x"][it, 0] = st["goal_x"][it]
    out["command"][it, :2] = st["v_ref"][it]
    out["terms"][it] = 0.0
    out["success"][it] = False
    out["diverged"][it] = False
