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
    h = _draw_episodes(env, idx)
    v, st, out = env._v, env._st, env._out
    dev = env.device
    it = torch.as_tensor(idx, dtype=torch.long, device=dev)
    f32 = lambda a: torch.as_tensor(a, dtype=torch.float32, device=dev)  # noqa: E731
    pool = env._pool_t
    # model rows (world, pool geom): MJWarp's batched geom fields
    for name in ("geom_pos", "geom_quat", "geom_size", "geom_rbound", "geom_aabb"):
        v[name][it[:, None], pool[None, :]] = f32(h[name])
    # static geoms' poses are MJWarp's make_data-time values: written here
    v["geom_xpos"][it[:, None], pool[None, :]] = f32(h["geom_pos"])
    v["geom_xmat"][it[:, None], pool[None, :]] = f32(h["geom_xmat"])
    q_free = torch.arange(env._q0, env._q0 + 7, device=dev)
    v["qpos"][it[:, None], q_free[None]] = f32(h["qpos"][:, :7])
    v["qpos"][it[:, None], env._joint_qpos[None]] = f32(h["qpos"][:, 7:])
    v["ctrl"][it[:, None], env._act_ids[None]] = env._nominal
    for key in ("v_ref", "yaw_ref", "yaw_lead", "goal_x", "max_top", "corners", "yc", "hy"):
        st[key][it] = f32(h[key])
    st["valid"][it] = torch.as_tensor(h["valid"], device=dev)
    for key in ("air_time", "last_foot_contact", "reached", "fallen", "steps"):
        st[key][it] = 0
    for key in ("terrain", "level"):
        out[key][it, 0] = torch.as_tensor(h[key], device=dev)
    out["levels"][it] = torch.as_tensor(h["levels"], device=dev)
    out["obstacle_height"][it, 0] = f32(h["obstacle"])
    out["goal_x"][it, 0] = st["goal_x"][it]
    out["command"][it, :2] = st["v_ref"][it]
    out["terms"][it] = 0.0
    out["success"][it] = False
    out["diverged"][it] = False


def _draw_episodes(env, idx: np.ndarray) -> dict[str, np.ndarray]:
    """The next episode of each world of ``idx``, drawn on the host: per world its pool's
    boxes, surface sections, start state, command, goal and levels, one array per field."""
    from sparsevis.envs.task import OBSTACLE_HEIGHT_PARAM

    k, B = len(idx), env._max_boxes
    shapes = {
        "geom_pos": (B, 3),
        "geom_quat": (B, 4),
        "geom_size": (B, 3),
        "geom_rbound": (B,),
        "geom_aabb": (B, 2, 3),
        "geom_xmat": (B, 3, 3),
        "corners": (B, 4, 2),
        "yc": (B,),
        "hy": (B,),
        "qpos": (7 + len(env._joint_qpos),),
        "v_ref": (2,),
        "yaw_ref": (),
        "yaw_lead": (),
        "goal_x": (),
        "max_top": (),
        "obstacle": (),
    }
    h = {name: np.empty((k, *shape)) for name, shape in shapes.items()}
    h["valid"] = np.empty((k, B), bool)
    h["terrain"], h["level"] = np.empty(k, np.int64), np.empty(k, np.int64)
    h["levels"] = np.empty((k, len(TERRAIN_KINDS)), np.int64)
    for j, i in enumerate(idx):
        ep = env._worlds[i].new_episode()
        f = pool_fields(ep.terrain, B)
        for name in ("pos", "quat", "size", "rbound", "aabb", "xmat"):
            h[f"geom_{name}"][j] = f[name]
        sec = surface_sections(ep.terrain, B)
        for name in ("corners", "yc", "hy", "valid"):
            h[name][j] = sec[name]
        yaw = ep.yaw
        h["qpos"][j, :7] = (0.0, 0.0, env._spawn_height, math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        h["qpos"][j, 7:] = ep.joints
        d = ep.draw
        h["v_ref"][j] = (d.vx, d.vy)
        h["yaw_lead"][j] = d.yaw_lead or 0.0
        h["yaw_ref"][j] = yaw + d.yaw_ref if d.yaw_lead is None else math.nan
        h["goal_x"][j], h["max_top"][j] = ep.goal_x, max_top(ep.terrain)
        h["terrain"][j], h["level"][j] = _TERRAIN_INDEX[d.terrain], ep.level
        h["levels"][j] = env._worlds[i].levels_vector(len(TERRAIN_KINDS))
        name = OBSTACLE_HEIGHT_PARAM.get(ep.terrain.kind)
        h["obstacle"][j] = float(ep.terrain.params.get(name, math.nan)) if name else math.nan
    return h


def episode_state(n: int, max_boxes: int, n_feet: int, dev) -> dict:
    """The per-world episode state of ``n`` worlds (zeros): the references and goal a new
    episode writes, its terrain's surface sections (``max_boxes`` per world), the swing clock
    of ``n_feet`` feet, the goal, fall and step bookkeeping of ``_step``."""
    f32 = dict(dtype=torch.float32, device=dev)
    B = max_boxes
    return {
        "v_ref": torch.zeros(n, 2, **f32),
        "yaw_ref": torch.zeros(n, **f32),
        "yaw_lead": torch.zeros(n, **f32),
        "goal_x": torch.zeros(n, **f32),
        "max_top": torch.zeros(n, **f32),
        "corners": torch.zeros(n, B, 4, 2, **f32),
        "yc": torch.zeros(n, B, **f32),
        "hy": torch.zeros(n, B, **f32),
        "valid": torch.zeros(n, B, dtype=torch.bool, device=dev),
        "air_time": torch.zeros(n, n_feet, **f32),
        "last_foot_contact": torch.zeros(n, n_feet, dtype=torch.bool, device=dev),
        "reached": torch.zeros(n, dtype=torch.bool, device=dev),
        "fallen": torch.zeros(n, dtype=torch.bool, device=dev),
        "steps": torch.zeros(n, dtype=torch.long, device=dev),
    }


def output_buffers(n: int, n_rays: int, dev) -> dict:
    """The buffers of the observation keys of ``n`` worlds (``specs.output_tensordict`` reads
    them), as before any episode: no level (-1), no obstacle height (NaN)."""
    from sparsevis.envs.task import PROPRIO_DIM, REWARD_TERM_NAMES

    f32 = dict(dtype=torch.float32, device=dev)
    return {
        "proprio": torch.zeros(n, PROPRIO_DIM, **f32),
        "rays": torch.zeros(n, n_rays, **f32),
        "base_pos": torch.zeros(n, 3, **f32),
        "terrain": torch.zeros(n, 1, dtype=torch.long, device=dev),
        "command": torch.zeros(n, 3, **f32),
        "goal_x": torch.zeros(n, 1, **f32),
        "level": torch.full((n, 1), -1, dtype=torch.long, device=dev),
        "levels": torch.full((n, len(TERRAIN_KINDS)), -1, dtype=torch.long, device=dev),
        "obstacle_height": torch.full((n, 1), math.nan, **f32),
        "success": torch.zeros(n, 1, dtype=torch.bool, device=dev),
        "diverged": torch.zeros(n, 1, dtype=torch.bool, device=dev),
        "terms": torch.zeros(n, len(REWARD_TERM_NAMES), **f32),
    }
