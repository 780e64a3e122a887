"""Reward terms of the paper (Eq. 2-6, Table I) as pure functions.

Each term takes plain arrays (SI units: N m, rad/s, rad, m/s) and its coefficient, so it can
be tested without a simulator.  ``collision``, ``feet_air_time``, ``base_height``,
``hip_height``, ``feet_stumble`` and ``feet_clearance`` are not the paper's (their coefficients
are 0 by default): legged_gym's penalty on terrain contacts of the legs, its reward for long
swings, costs on a sinking base and on sinking hips, legged_gym's stumble cost and a cost on
feet that travel low. ``REWARD_TERMS`` is the table the Task sums; the coefficients come
from ``conf/env/*.yaml`` (``env.reward``).
"""

from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np
import torch


def wrap_angle(angle):
    """Wrap an angle (rad) to [-pi, pi); floats stay floats, arrays are wrapped elementwise."""
    if isinstance(angle, (float, torch.Tensor)):  # torch's % is a floor modulo, as Python's
        return (angle + math.pi) % (2 * math.pi) - math.pi
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi


# Every term broadcasts over leading batch dimensions: the batched env evaluates them for all
# its robots at once, a single Task for one; the last axis holds vector components. Torch
# tensors (the Warp backend's, on its device) stay tensors; numpy results are unchanged.


def _sq_norm(x):
    """||x||^2 over the last axis."""
    if isinstance(x, torch.Tensor):
        return (x * x).sum(dim=-1)
    x = np.asarray(x)
    return np.einsum("...i,...i->...", x, x)


def torque_reward(torque, c_tau: float):
    """Eq. 2: ``r_tau = c_tau ||tau||^2`` with ``c_tau < 0``; torques in N m."""
    return c_tau * _sq_norm(torque)


def joint_velocity_reward(qvel, c_qdot: float):
    """Eq. 3: ``r_qdot = c_qdot ||qdot||^2`` with ``c_qdot < 0``; joint velocities in rad/s."""
    return c_qdot * _sq_norm(qvel)


def orientation_reward(roll, pitch, c_orient: float):
    """Eq. 4: ``r_phi_theta = c (|phi| + |theta|) / pi`` with ``c < 0``; angles in rad."""
    return c_orient * (abs(roll) + abs(pitch)) / math.pi


def velocity_reward(v_ref, v, c_v: float, v_ref_min: float):
    """Eq. 5: ``r_v = 1 - c_v ||(v_ref - v) / ||v_ref|| ||^2`` with ``c_v > 0``.

    Planar velocities in m/s in the heading (yaw) frame. The paper divides by ``||v_ref||``,
    undefined for the standing commands of the warm-up (v_ref = 0 after clipping below
    0.15 m/s). We divide by ``max(||v_ref||, v_ref_min)`` with ``v_ref_min = 0.15`` m/s, the
    smallest non-zero command speed: the normalisation is the paper's for every moving
    command and standing still is rewarded 1 at zero velocity, with a velocity error scaled
    as if the command were 0.15 m/s.
    """
    if isinstance(v_ref, torch.Tensor):
        scale = torch.clamp(torch.linalg.vector_norm(v_ref, dim=-1), min=v_ref_min)
        return 1.0 - c_v * _sq_norm(v_ref - v) / scale**2
    v_ref, v = np.asarray(v_ref, dtype=np.float64), np.asarray(v, dtype=np.float64)
    scale = np.maximum(np.linalg.norm(v_ref, axis=-1), v_ref_min)
    err = v_ref - v
    return 1.0 - c_v * np.einsum("...i,...i->...", err, err) / scale**2


def heading_reward(yaw_error, c_psi: float, psi_clip: float):
    """Eq. 6: ``r_psi = c_psi min(|(psi_ref - psi) / pi|, psi_clip)`` with ``c_psi < 0``."""
    if isinstance(yaw_error, torch.Tensor):
        return c_psi * torch.clamp(wrap_angle(yaw_error).abs() / math.pi, max=psi_clip)
    return c_psi * np.minimum(np.abs(wrap_angle(np.asarray(yaw_error, dtype=np.float64))) / math.pi, psi_clip)


def penalised_contact_count(contact_geoms, is_terrain, is_penalised, geom_body) -> int:
    """Distinct robot bodies in contact with the terrain through a penalised geom.

    ``contact_geoms`` ``(k, 2)``: the geom pairs of the current contacts; ``is_terrain`` and
    ``is_penalised`` ``(ngeom,)`` masks; ``geom_body`` ``(ngeom,)`` each geom's body.  A body
    counts once however many of its geoms touch (legged_gym counts bodies)."""
    pairs = np.asarray(contact_geoms).reshape(-1, 2)
    g0, g1 = pairs[:, 0], pairs[:, 1]
    robot_geom = np.concatenate([g1[is_terrain[g0] & is_penalised[g1]], g0[is_terrain[g1] & is_penalised[g0]]])
    return int(np.unique(geom_body[robot_geom]).size)


def collision_reward(count, c_collision: float):
    """Not in the paper: legged_gym's ``collision`` term, ``c_collision`` per penalised body
    touching the terrain (``count``), with ``c_collision <= 0``.

    legged_gym (``_reward_collision``, scale -1) multiplies every scale by its control dt, as
    it does its velocity-tracking term (scale 1); our Eq. 5 term is 1 per control step at
    perfect tracking, so -1 per body and step keeps legged_gym's ratio of the two."""
    if isinstance(count, torch.Tensor):
        return c_collision * count
    return c_collision * np.asarray(count, dtype=np.float64)


def feet_air_time_step(air_time, last_contact, contact, dt: float):
    """One control step of legged_gym's swing clock (``_reward_feet_air_time``), per foot.

    ``air_time`` (s) and ``last_contact`` are the clock before the step, ``contact`` whether
    each foot touches the terrain after it, ``dt`` the control step (s).  A foot touches down
    (``first_contact``) when it was in the air and touches now or touched a step ago (legged_gym
    filters contacts over two steps, as a foot can bounce).  Returns ``(first_contact,
    swing, air_time_next)``: ``swing`` is the air time including this step, the quantity a
    touchdown is rewarded for, and the clock restarts at 0 on every (filtered) contact.
    """
    if isinstance(air_time, torch.Tensor):
        filtered = contact | last_contact
        swing = air_time + dt
        return (air_time > 0.0) & filtered, swing, torch.where(filtered, torch.zeros_like(swing), swing)
    air_time, contact = np.asarray(air_time, dtype=np.float64), np.asarray(contact, dtype=bool)
    filtered = contact | np.asarray(last_contact, dtype=bool)
    first_contact = (air_time > 0.0) & filtered
    swing = air_time + dt
    return first_contact, swing, np.where(filtered, 0.0, swing)


def feet_air_time_reward(swing, first_contact, v_ref, c_air: float, threshold: float, min_command: float):
    """Not in the paper: legged_gym's ``feet_air_time`` term, ``c_air sum_f (t_air,f -
    threshold)`` over the feet touching down this step, 0 for commands slower than
    ``min_command`` (m/s): a swing longer than ``threshold`` (s) earns, a shorter one costs.

    legged_gym's scale is 1 per second of extra swing at 50 Hz control, against a tracking
    term of at most 1 per step, both times its dt (0.02 s). This is an event term, not a
    per-step one: at our 100 Hz control the velocity term (Eq. 5) pays twice as many steps per
    second, so ``c_air = 2`` keeps legged_gym's ratio of the two per second of walking."""
    if isinstance(swing, torch.Tensor):
        moving = torch.linalg.vector_norm(v_ref, dim=-1) > min_command
        return c_air * torch.where(first_contact, swing - threshold, torch.zeros_like(swing)).sum(dim=-1) * moving
    swing, first_contact = np.asarray(swing, dtype=np.float64), np.asarray(first_contact, dtype=bool)
    moving = np.linalg.norm(np.asarray(v_ref, dtype=np.float64), axis=-1) > min_command
    return c_air * np.where(first_contact, swing - threshold, 0.0).sum(axis=-1) * moving


def base_height_reward(height, c_base_height: float, target: float):
    """Not in the paper: ``c min(height - target, 0)^2`` with ``c <= 0``, a cost on a base
    lower than ``target`` (m) above the ground under its hips (``height``, m).

    One-sided, unlike legged_gym's ``base_height`` (a square both ways): it does not pull a
    gait that walks tall down to a target, it only charges sinking. Session 9 saw why that
    matters on stairs: stepping its fore feet onto an 18 cm tread, the policy lets its front
    sag (the soft P = 50 joints fold under the load) and pitches nose-down into the next
    riser (``contact:RF_HIP``) instead of lifting its body."""
    if isinstance(height, torch.Tensor):
        return c_base_height * torch.clamp(height - target, max=0.0) ** 2
    return c_base_height * np.minimum(np.asarray(height, dtype=np.float64) - target, 0.0) ** 2


def hip_height_reward(heights, c_hip_height: float, target: float):
    """Not in the paper: ``c sum_i min(heights_i - target, 0)^2`` with ``c <= 0`` over the four
    hips, each hip's height (m, last axis) above the ground under that hip.

    ``base_height_reward`` watches the base above the *mean* ground under the hips, so a body
    level with the ground behind it and nose-down at the stairs pays nothing while its mean
    ground is low. Session 10 saw that on 17-20 cm risers: the base at its flat-ground height,
    pitched 5-9 degrees nose-down, the fore thigh meeting riser 2's edge. Charging each hip
    above its own ground asks the fore hips to rise with the treads under them: the body
    pitches up along a 34-degree flight."""
    return c_hip_height * base_height_reward(heights, 1.0, target).sum(-1)


#: legged_gym's stumble test: a foot stumbles when its contact force's horizontal part
#: exceeds this many times its vertical part (the foot pushes into a riser face).
STUMBLE_RATIO = 5.0


def is_stumble(normal):
    """legged_gym's stumble test (``_reward_feet_stumble``: ``|F_xy| > 5 |F_z|``) on a foot's
    contact normals ``(..., 3)`` (world axes): the normal force of a contact whose normal is
    that horizontal, a toe against a riser face, fails it. MuJoCo's contact forces of the
    state in hand are not available between dm_control's split steps, so the normal stands
    for the force (friction, at most 0.8 of the normal force here, is left out)."""
    if isinstance(normal, torch.Tensor):
        return torch.linalg.vector_norm(normal[..., :2], dim=-1) > STUMBLE_RATIO * normal[..., 2].abs()
    n = np.asarray(normal, dtype=np.float64)
    return np.linalg.norm(n[..., :2], axis=-1) > STUMBLE_RATIO * np.abs(n[..., 2])


def feet_stumble_reward(stumbled, c_feet_stumble: float):
    """Not in the paper: legged_gym's ``feet_stumble`` term, ``c_feet_stumble`` (<= 0) on each
    control step on which a foot stumbles (``stumbled``, 0 / 1: :func:`is_stumble` of any
    foot's terrain contact). Scale -1 per step keeps legged_gym's ratio to the tracking term,
    as ``collision_reward`` does."""
    return c_feet_stumble * stumbled


#: The foot speed (m/s) at which ``feet_clearance_reward`` charges a foot ~76% of its deficit:
#: ``tanh(CLEARANCE_SPEED_GAIN * speed)``, Isaac Lab's ``tanh_mult`` of 2 s/m (Spot's
#: ``foot_clearance_reward``), so that a foot in stance (at rest) pays nothing.
CLEARANCE_SPEED_GAIN = 2.0


def feet_clearance_reward(clearance, foot_speed, c_feet_clearance: float, target: float):
    """Not in the paper: ``c sum_i max(target - clearance_i, 0) tanh(2 speed_i)`` with ``c <= 0``
    over the four feet: each foot's lowest point above the terrain under its centre (m, last
    axis) and its horizontal speed (m/s). A foot moving low over the terrain pays for its
    deficit below ``target``; a foot at rest (in stance) or above the target pays nothing.
    Isaac Lab's Spot task rewards the squared error to a swing height the same way (weighted by
    the foot's speed); the one-sided deficit here asks a foot to lift before it travels and
    leaves a high swing free, as a riser needs."""
    if isinstance(clearance, torch.Tensor):
        deficit = torch.clamp(target - clearance, min=0.0) * torch.tanh(CLEARANCE_SPEED_GAIN * foot_speed)
        return c_feet_clearance * deficit.sum(-1)
    deficit = np.maximum(target - np.asarray(clearance, dtype=np.float64), 0.0)
    return c_feet_clearance * (deficit * np.tanh(CLEARANCE_SPEED_GAIN * np.asarray(foot_speed))).sum(-1)


# name -> term(step quantities, reward coefficients); the Task sums them all.
REWARD_TERMS: Mapping[str, Callable[[Mapping[str, np.ndarray], Mapping[str, float]], np.ndarray]] = {
    "torque": lambda s, c: torque_reward(s["torque"], c["c_tau"]),
    "joint_velocity": lambda s, c: joint_velocity_reward(s["qvel"], c["c_qdot"]),
    "orientation": lambda s, c: orientation_reward(s["roll"], s["pitch"], c["c_orient"]),
    "velocity": lambda s, c: velocity_reward(s["v_ref"], s["v_heading"], c["c_v"], c["v_ref_min"]),
    "heading": lambda s, c: heading_reward(s["yaw_error"], c["c_psi"], c["psi_clip"]),
    "collision": lambda s, c: collision_reward(s["collision_count"], c["c_collision"]),
    "feet_air_time": lambda s, c: feet_air_time_reward(
        s["swing"],
        s["first_contact"],
        s["v_ref"],
        c["c_feet_air_time"],
        c["feet_air_time_threshold"],
        c["feet_air_time_min_command"],
    ),
    "base_height": lambda s, c: base_height_reward(s["base_height"], c["c_base_height"], c["base_height_target"]),
    "hip_height": lambda s, c: hip_height_reward(s["hip_height"], c["c_hip_height"], c["hip_height_target"]),
    "feet_stumble": lambda s, c: feet_stumble_reward(s["stumbled"], c["c_feet_stumble"]),
    "feet_clearance": lambda s, c: feet_clearance_reward(
        s["foot_clearance"], s["foot_speed"], c["c_feet_clearance"], c["feet_clearance_target"]
    ),
}


def step_reward(terms: np.ndarray, fallen, fall_penalty: float):
    """The reward of a control step: the sum of the Table I terms (last axis) plus
    ``fall_penalty`` on the step that ends in a fall; broadcasts over robots."""
    return terms.sum(axis=-1) + np.where(fallen, fall_penalty, 0.0)
