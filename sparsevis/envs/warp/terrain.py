"""Per-world terrain for the Warp backend: a ``TerrainSpec`` as the pool's geom fields.

The CPU arena (``TerrainArena.apply``) writes one spec into one compiled model; here every
world of one ``mujoco_warp`` model has its own copy of the pool's geom fields (the Model's
``*``-batched ``geom_pos``, ``geom_quat``, ``geom_size``, ``geom_aabb``, ``geom_rbound``),
so a reset writes a new terrain into its world's rows and nothing is recompiled.

``pool_fields`` is the arena's maths on arrays (parked boxes, quaternions, bounding sphere and
local AABB), so both backends build the same boxes. MJWarp computes the pose of world-body
(static) geoms once in ``make_data`` and never again, so ``geom_xpos``/``geom_xmat`` of the
pool are written here too, as ``apply`` does in ``MjData``. MJWarp has no BVH midphase on
the broadphase path (NxN or sweep-and-prune over ``geom_aabb``/``geom_rbound``), so there is
no hierarchy to refit and ``geom_sameframe`` is not read.

``surface_height`` is ``TerrainSpec.height_at`` on tensors, batched over worlds: the fall
test's height above the terrain runs on the device.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from sparsevis.envs.terrain.arena import _PARK_HALF, _PARK_POS
from sparsevis.envs.terrain.spec import TerrainSpec


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions (w, x, y, z) -> (n, 3, 3) rotation matrices (``mju_quat2Mat``'s
    formula, vectorised)."""
    q = np.asarray(quat, dtype=np.float64).reshape(-1, 4)
    w, x, y, z = q.T
    return np.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    ).reshape(-1, 3, 3)


def pool_fields(spec: TerrainSpec, max_boxes: int) -> dict[str, np.ndarray]:
    """The pool's geom fields for ``spec``: box k of the spec in pool slot k, the rest parked
    (``TerrainArena.apply``'s values). Keys: ``pos`` (B, 3), ``quat`` (B, 4), ``size`` (B, 3),
    ``rbound`` (B,), ``aabb`` (B, 2, 3: centre, half-sizes), ``xmat`` (B, 3, 3)."""
    if len(spec.boxes) > max_boxes:
        raise ValueError(
            f"terrain {spec.kind!r} has {len(spec.boxes)} boxes but the pool holds max_boxes = {max_boxes}"
        )
    pos = np.tile(_PARK_POS, (max_boxes, 1)).astype(np.float64)
    size = np.full((max_boxes, 3), _PARK_HALF)
    quat = np.tile((1.0, 0.0, 0.0, 0.0), (max_boxes, 1))
    for k, box in enumerate(spec.boxes):
        pos[k], size[k], quat[k] = box.center, box.half_size, box.quat
    aabb = np.stack([np.zeros_like(size), size], axis=1)
    return {
        "pos": pos,
        "quat": quat,
        "size": size,
        "rbound": np.linalg.norm(size, axis=1),
        "aabb": aabb,
        "xmat": quat_to_mat(quat),
    }


def max_top(spec: TerrainSpec) -> float:
    """The highest point of the terrain (m): a box pitched by p tops out at
    cz + |sin p| hx + cos p hz (``LocomotionTask.initialize_episode``'s bound)."""
    return max(
        (
            b.center[2] + abs(math.sin(b.pitch)) * b.half_size[0] + math.cos(b.pitch) * b.half_size[2]
            for b in spec.boxes
        ),
        default=0.0,
    )


def surface_sections(spec: TerrainSpec, max_boxes: int) -> dict[str, np.ndarray]:
    """What ``surface_height`` needs of a spec, padded to the pool: the x-z corners of each
    box's cross-section ``corners`` (B, 4, 2), its y centre ``yc`` and half-width ``hy`` (B,),
    and ``valid`` (B,) (False for unused slots)."""
    corners = np.zeros((max_boxes, 4, 2))
    yc, hy = np.zeros(max_boxes), np.zeros(max_boxes)
    valid = np.zeros(max_boxes, dtype=bool)
    for k, b in enumerate(spec.boxes):
        corners[k], yc[k], hy[k], valid[k] = b.corners_xz(), b.center[1], b.half_size[1], True
    return {"corners": corners, "yc": yc, "hy": hy, "valid": valid}


def surface_height(
    x: torch.Tensor, y: torch.Tensor, corners: torch.Tensor, yc: torch.Tensor, hy: torch.Tensor, valid: torch.Tensor
) -> torch.Tensor:
    """``TerrainSpec.height_at`` per world: heights (m) of the walkable surface at points
    ``x, y`` (W, P) of world w, from its boxes' sections (``surface_sections``, stacked to
    (W, B, ...)). The upper envelope of each box's x-z section where the point lies within its
    y extent, and 0 on bare ground."""
    p = corners  # (W, B, 4, 2): edges p -> q
    q = torch.roll(corners, -1, dims=2)
    px, pz, qx, qz = p[..., 0], p[..., 1], q[..., 0], q[..., 1]
    dx = qx - px
    sloped = dx.abs() > 1e-12  # vertical edges never hold the top of a section
    xe = x[:, :, None, None]  # (W, P, 1, 1) against (W, 1, B, 4)
    px, pz, qx, qz, dx, sloped = (t[:, None] for t in (px, pz, qx, qz, dx, sloped))
    within = sloped & (xe >= torch.minimum(px, qx)) & (xe <= torch.maximum(px, qx))
    t = (xe - px) / torch.where(sloped, dx, torch.ones_like(dx))
    neg_inf = torch.tensor(-math.inf, dtype=corners.dtype, device=corners.device)
    z = torch.where(within, pz + t * (qz - pz), neg_inf)
    top = z.amax(dim=-1)  # (W, P, B)
    inside = ((y[:, :, None] - yc[:, None]).abs() <= hy[:, None]) & valid[:, None]
    top = torch.where(inside, top, neg_inf)
    return torch.clamp(top.amax(dim=-1), min=0.0)
