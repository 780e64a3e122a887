"""Runaway physics: a finite state that has left physical bounds ends its episode as diverged.

MuJoCo flags only non-finite or astronomically large states (``mjWARN_BADQVEL`` at 1e10); a
base velocity of 1e6 m/s is neither, and the robot flies off for the rest of the episode
with rewards of -1e12. ``is_runaway`` catches it: the base faster than ``max_speed`` (m/s,
linear) or outside the arena (beyond the ground plane's half-size in x or y, or its height
outside ``[min_height, max_height]``). The batched env then ends the episode as it does on
MuJoCo's own warnings (``diverged``, ``terminated``, reward 0, observation zeroed).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from sparsevis.schema import EnvConfig

__all__ = ["RunawayLimits", "is_runaway", "runaway_limits"]


class RunawayLimits(NamedTuple):
    max_speed: float  # m/s, base linear speed
    half_x: float  # m, the arena (ground plane) half-size
    half_y: float
    min_height: float  # m, base z
    max_height: float


def runaway_limits(env: EnvConfig) -> RunawayLimits:
    """The bounds of a checked env config (``env.runaway``, the arena's half sizes)."""
    r = env.runaway
    gx, gy = env.terrain.ground_size
    return RunawayLimits(float(r.max_speed), float(gx), float(gy), float(r.min_height), float(r.max_height))


def is_runaway(qpos: np.ndarray, qvel: np.ndarray, limits: RunawayLimits) -> bool:
    """Whether the floating base (``qpos[:3]`` position, ``qvel[:3]`` linear velocity, world
    frame: the free joint comes first) has left the bounds."""
    x, y, z = qpos[0], qpos[1], qpos[2]
    vx, vy, vz = qvel[0], qvel[1], qvel[2]
    return bool(
        vx * vx + vy * vy + vz * vz > limits.max_speed**2
        or abs(x) > limits.half_x
        or abs(y) > limits.half_y
        or not limits.min_height <= z <= limits.max_height
    )
