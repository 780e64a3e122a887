"""The Task's per-step quantities on tensors, batched over worlds (``task.measure_tasks`` for
the Warp backend): state, proprioception, reward terms and the fall test.

Pure functions of the state tensors and the layout's index arrays; the reward terms are the
very functions of ``rewards.REWARD_TERMS`` (they take torch tensors too), so both backends
sum the same maths.
"""

from __future__ import annotations

import math
from typing import Mapping

import torch

from sparsevis.envs import rewards


def euler_from_matrix(rot: torch.Tensor):
    """(roll, pitch, yaw) in rad, Z-Y-X convention (``task.euler_from_matrix`` on tensors)."""
    pitch = -torch.asin(torch.clamp(rot[..., 2, 0], -1.0, 1.0))
    roll = torch.atan2(rot[..., 2, 1], rot[..., 2, 2])
    yaw = torch.atan2(rot[..., 1, 0], rot[..., 0, 0])
    return roll, pitch, yaw


def heading_frame(v_world: torch.Tensor, yaw: torch.Tensor) -> torch.Tensor:
    """The planar part of world vectors in the heading frame (``task.heading_frame``)."""
    c, s = torch.cos(yaw), torch.sin(yaw)
    vx, vy = v_world[..., 0], v_world[..., 1]
    return torch.stack([c * vx + s * vy, -s * vx + c * vy], dim=-1)


def contact_counts(
    geom: torch.Tensor,
    worldid: torch.Tensor,
    active: torch.Tensor,
    slot: torch.Tensor,
    is_terrain: torch.Tensor,
    n_world: int,
    n_slots: int,
) -> torch.Tensor:
    """Per world and slot, whether a geom mapped to that slot touches the terrain.

    ``geom`` (C, 2), ``worldid`` (C,), ``active`` (C,) bool: MJWarp's flat contact list and
    which of its entries are live; ``slot`` (ngeom,): each geom's slot (-1: not counted);
    ``is_terrain`` (ngeom,) bool. Returns (n_world, n_slots) bool. (The CPU Task reads the
    same pairs from ``MjData.contact``; one world's contacts are one row here.)
    """
    g0, g1 = geom[:, 0].long(), geom[:, 1].long()
    # the robot side of a terrain contact, or -1
    robot = torch.where(is_terrain[g0], g1, torch.where(is_terrain[g1], g0, torch.full_like(g0, -1)))
    s = torch.where(robot >= 0, slot[robot.clamp(min=0)], torch.full_like(robot, -1))
    hit = active & (s >= 0)
    flat = worldid.long().clamp(0, n_world - 1) * n_slots + s.clamp(min=0)
    counts = torch.zeros(n_world * n_slots, dtype=torch.int32, device=geom.device)
    counts.index_add_(0, flat, hit.to(torch.int32))
    return counts.view(n_world, n_slots) > 0


def fatal_contacts(
    geom: torch.Tensor, worldid: torch.Tensor, active: torch.Tensor, fatal_pair: torch.Tensor, n_world: int
) -> torch.Tensor:
    """(n_world,) bool: a contact between the terrain and a body that must not touch it
    (``fatal_pair`` (ngeom, ngeom), the Task's ``_fatal_pair``)."""
    bad = active & fatal_pair[geom[:, 0].long(), geom[:, 1].long()]
    out = torch.zeros(n_world, dtype=torch.int32, device=geom.device)
    out.index_add_(0, worldid.long().clamp(0, n_world - 1), bad.to(torch.int32))
    return out > 0


def measure(s: Mapping[str, torch.Tensor], coeffs: Mapping[str, float], control_dt: float) -> dict:
    """Every quantity ``measure_tasks`` computes, from the raw state ``s``:

    ``pos`` (W, 3), ``rot`` (W, 3, 3) base pose; ``v_world`` (W, 3), ``w_body`` (W, 3);
    ``q``, ``qvel``, ``torque`` (W, 12); ``v_ref`` (W, 2); ``yaw_ref`` (W,) (NaN: ``yaw_lead``
    ahead of the measured yaw) and ``yaw_lead`` (W,); ``collision_count`` (W,);
    ``foot_contact``, ``air_time``, ``last_foot_contact`` (W, 4).
    Returns the batch of ``measure_tasks`` (with ``"terms"`` (W, n_terms)) and ``"proprio"``
    (W, 37); the fall test is ``fall_test``'s.
    """
    pos, rot, v_world, w_body = s["pos"], s["rot"], s["v_world"], s["w_body"]
    roll, pitch, yaw = euler_from_matrix(rot)
    yaw_ref = torch.where(torch.isnan(s["yaw_ref"]), yaw + s["yaw_lead"], s["yaw_ref"])
    batch = {
        "base_pos": pos,
        "rot": rot,
        "roll": roll,
        "pitch": pitch,
        "yaw": yaw,
        "yaw_error": rewards.wrap_angle(yaw_ref - yaw),
        "v_ref": s["v_ref"],
        "v_heading": heading_frame(v_world, yaw),
        "v_body": torch.einsum("nji,nj->ni", rot, v_world),
        "w_body": w_body,
        "q": s["q"],
        "qvel": s["qvel"],
        "torque": s["torque"],
        "collision_count": s["collision_count"],
        "foot_contact": s["foot_contact"],
        "base_height": pos[:, 2],  # above z = 0: env.reward.c_base_height is refused on Warp
        "hip_height": torch.zeros_like(s["foot_contact"], dtype=pos.dtype),  # c_hip_height is refused too
        "stumbled": torch.zeros_like(pos[:, 0]),  # c_feet_stumble is refused on Warp as well
        "foot_clearance": torch.zeros_like(s["foot_contact"], dtype=pos.dtype),  # c_feet_clearance is refused too
        "foot_speed": torch.zeros_like(s["foot_contact"], dtype=pos.dtype),
    }
    batch["first_contact"], batch["swing"], batch["air_time_next"] = rewards.feet_air_time_step(
        s["air_time"], s["last_foot_contact"], s["foot_contact"], control_dt
    )
    batch["terms"] = torch.stack([fn(batch, coeffs) for fn in rewards.REWARD_TERMS.values()], dim=-1)
    batch["proprio"] = torch.cat(
        [
            pos[:, 2:3],
            rot[:, 2],
            batch["yaw_error"][:, None],
            s["v_ref"] - batch["v_heading"],
            s["q"],
            batch["v_body"],
            w_body,
            s["qvel"],
        ],
        dim=1,
    ).to(torch.float32)
    return batch


def fall_test(
    pos: torch.Tensor,
    rot: torch.Tensor,
    fatal: torch.Tensor,
    surface_min: torch.Tensor,
    cos_max_tilt: float,
    min_base_height: float,
) -> torch.Tensor:
    """(W,) bool: a tilt beyond the limit, a fatal contact, or the base lower than
    ``min_base_height`` above ``surface_min``, the lowest terrain under the base and its hips
    (the Task's three tests)."""
    return (rot[:, 2, 2] < cos_max_tilt) | fatal | (pos[:, 2] - surface_min < min_base_height)


def ray_directions(directions_body: torch.Tensor, rot: torch.Tensor) -> torch.Tensor:
    """World directions (W, R, 3) of the fan's base-frame directions (R, 3) for rotations
    (W, 3, 3) (``RayFan.cast_many``'s product)."""
    return torch.matmul(directions_body, rot.transpose(1, 2))


def ray_readings(dist: torch.Tensor, geomid: torch.Tensor, max_distance: float) -> torch.Tensor:
    """``sensors``' convention: no hit, or a hit beyond ``max_distance``, reads +inf."""
    return torch.where((geomid < 0) | (dist > max_distance), torch.full_like(dist, math.inf), dist)


def diverged(qpos: torch.Tensor, qvel: torch.Tensor, q0: int, v0: int, lim) -> torch.Tensor:
    """Per world: a non-finite state (MJWarp raises no MuJoCo warnings) or a runaway base
    (``runaway.is_runaway`` on tensors: ``lim`` a ``RunawayLimits``; the free joint's
    position at ``qpos[:, q0:q0 + 3]``, its linear velocity at ``qvel[:, v0:v0 + 3]``)."""
    pos, vel = qpos[:, q0 : q0 + 3], qvel[:, v0 : v0 + 3]
    out = ~(torch.isfinite(qpos).all(1) & torch.isfinite(qvel).all(1))
    out |= (
        ((vel * vel).sum(1) > lim.max_speed**2)
        | (pos[:, 0].abs() > lim.half_x)
        | (pos[:, 1].abs() > lim.half_y)
        | (pos[:, 2] < lim.min_height)
        | (pos[:, 2] > lim.max_height)
    )
    return out
