"""Reward terms of the paper (Eq. 2-6, Table I) as pure functions.

Each term takes plain arrays (SI units: N m, rad/s, rad, m/s) and its coefficient, so it can
be tested without a simulator. ``REWARD_TERMS`` is the table the Task sums; the
coefficients come from ``conf/env/*.yaml`` (``env.reward``).
"""

from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np


def wrap_angle(angle):
    """Wrap an angle (rad) to [-pi, pi); floats stay floats, arrays are wrapped elementwise."""
    if isinstance(angle, float):
        return (angle + math.pi) % (2 * math.pi) - math.pi
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi


def torque_reward(torque: np.ndarray, c_tau: float) -> float:
    """Eq. 2: ``r_tau = c_tau ||tau||^2`` with ``c_tau < 0``; torques in N m."""
    return float(c_tau * np.dot(torque, torque))


def joint_velocity_reward(qvel: np.ndarray, c_qdot: float) -> float:
    """Eq. 3: ``r_qdot = c_qdot ||qdot||^2`` with ``c_qdot < 0``; joint velocities in rad/s."""
    return float(c_qdot * np.dot(qvel, qvel))


def orientation_reward(roll: float, pitch: float, c_orient: float) -> float:
    """Eq. 4: ``r_phi_theta = c (|phi| + |theta|) / pi`` with ``c < 0``; angles in rad."""
    return float(c_orient * (abs(roll) + abs(pitch)) / math.pi)


def velocity_reward(v_ref: np.ndarray, v: np.ndarray, c_v: float, v_ref_min: float) -> float:
    """Eq. 5: ``r_v = 1 - c_v ||(v_ref - v) / ||v_ref|| ||^2`` with ``c_v > 0``.

    Planar velocities in m/s in the heading (yaw) frame. The paper divides by ``||v_ref||``,
    undefined for the standing commands of the warm-up (v_ref = 0 after clipping below
    0.15 m/s). We divide by ``max(||v_ref||, v_ref_min)`` with ``v_ref_min = 0.15`` m/s, the
    smallest non-zero command speed: the normalisation is the paper's for every moving
    command and standing still is rewarded 1 at zero velocity, with a velocity error scaled
    as if the command were 0.15 m/s.
    """
    scale = max(math.hypot(v_ref[0], v_ref[1]), v_ref_min)
    ex, ey = (v_ref[0] - v[0]) / scale, (v_ref[1] - v[1]) / scale
    return float(1.0 - c_v * (ex * ex + ey * ey))


def heading_reward(yaw_error: float, c_psi: float, psi_clip: float) -> float:
    """Eq. 6: ``r_psi = c_psi min(|(psi_ref - psi) / pi|, psi_clip)`` with ``c_psi < 0``."""
    return float(c_psi * min(abs(wrap_angle(float(yaw_error))) / math.pi, psi_clip))


# name -> term(step quantities, reward coefficients); the Task sums them all.
REWARD_TERMS: Mapping[str, Callable[[Mapping[str, np.ndarray], Mapping[str, float]], float]] = {
    "torque": lambda s, c: torque_reward(s["torque"], c["c_tau"]),
    "joint_velocity": lambda s, c: joint_velocity_reward(s["qvel"], c["c_qdot"]),
    "orientation": lambda s, c: orientation_reward(s["roll"], s["pitch"], c["c_orient"]),
    "velocity": lambda s, c: velocity_reward(s["v_ref"], s["v_heading"], c["c_v"], c["v_ref_min"]),
    "heading": lambda s, c: heading_reward(s["yaw_error"], c["c_psi"], c["psi_clip"]),
}
