"""Sparse depth sensor: a vertical fan of rays in the robot's sagittal plane (Fig. 2).

Geometry (base frame: +x forward, +z up): ``n_rays`` rays leave one point at the front
of the base and are spread evenly over a vertical field of view ``fov``. Ray 1 (index 0)
points straight down; ray k (1-based) makes the angle ``theta_k = (k - 1) * fov / (n - 1)``
with the downward vertical, tilted forward, so on flat ground at sensor height ``h`` it
measures ``h / cos(theta_k)`` and hits the ground ``h * tan(theta_k)`` ahead of the sensor.
The fan is rigidly attached to the base: it pitches and rolls with the body.

Readings are raw distances in metres along each ray; a ray that meets no terrain within
``max_distance`` reports ``NO_HIT`` (+inf). Clipping to the 0.1-8 m range of commercial
sensors is the job of ``sparsevis.transforms.RayClip``, not of the sensor.

Only terrain geoms (geom group ``terrain_group``) are seen: the rays travel between the
legs in the sagittal plane, and the robot's own geoms sit in another group. The fan is cast
once per control step with one ``mj_multiRay`` call, not as per-physics-step rangefinders.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sparsevis.schema.rules import check_rules
from sparsevis.schema.sensor import SensorConfig

NO_HIT = float("inf")


def fan_angles(n_rays: int, fov: float) -> np.ndarray:
    """Angles (rad) of the rays from the downward vertical: ``linspace(0, fov, n_rays)``."""
    check_rules(SensorConfig, {"n_rays": n_rays}, "sensor")  # >= 2 rays span a field of view
    # In rad here; SensorConfig's fov_deg declares the same range in degrees.
    if not 0.0 < fov < math.pi / 2:
        raise ValueError(f"fov={fov} rad must lie in (0, pi/2) for rays that reach the ground")
    return np.linspace(0.0, fov, n_rays)


def fan_directions(angles: np.ndarray) -> np.ndarray:
    """Unit ray directions in the base frame, shape ``(n, 3)``: ``(sin t, 0, -cos t)``."""
    angles = np.asarray(angles, dtype=np.float64)
    return np.stack([np.sin(angles), np.zeros_like(angles), -np.cos(angles)], axis=-1)


def flat_ground_distances(height: float, angles: np.ndarray) -> np.ndarray:
    """Distances (m) the rays read over flat ground from a level sensor at ``height``."""
    return height / np.cos(np.asarray(angles, dtype=np.float64))


def inter_ray_spacing(height: float, theta_i: float, theta_j: float) -> float:
    """Paper's design guide: ground distance between the hits of rays i and j,
    ``d_ij = h (tan theta_j - tan theta_i)``, angles from the downward vertical."""
    return height * (math.tan(theta_j) - math.tan(theta_i))


def min_rays_for_foot(height: float, foot_size: float, fov: float, max_rays: int = 1000) -> int:
    """Smallest N whose first gap ``d_12 = h tan(fov / (N - 1))`` is below the foot size.

    With the paper's h = 0.5 m, d_foot = 0.055 m and a 60 degree field of view this is 11.
    """
    if height <= 0 or foot_size <= 0:
        raise ValueError(f"height={height} and foot_size={foot_size} must be > 0")
    for n in range(2, max_rays + 1):
        if inter_ray_spacing(height, 0.0, fov / (n - 1)) < foot_size:
            return n
    raise ValueError(f"no N <= {max_rays} gives d_12 < {foot_size} m at h = {height} m")


class RayFan:
    """Casts the fan from a site on the robot's base.

    Args:
        n_rays: number of rays (the paper: 11).
        fov: vertical field of view in rad (the paper: 60 degrees, Intel RealSense D435).
        max_distance: rays longer than this report ``NO_HIT`` (m).
        terrain_group: MuJoCo geom group the rays can see.
    """

    def __init__(self, n_rays: int, fov: float, max_distance: float = 20.0, terrain_group: int = 0):
        check_rules(SensorConfig, {"max_distance": max_distance}, "sensor")
        if not 0 <= terrain_group < 6:
            raise ValueError(f"terrain_group={terrain_group} must be a MuJoCo geom group 0..5")
        self.angles = fan_angles(n_rays, fov)
        self.directions_body = fan_directions(self.angles)
        self.max_distance = float(max_distance)
        self._geomgroup = np.zeros(6, dtype=np.uint8)
        self._geomgroup[terrain_group] = 1

    @property
    def n_rays(self) -> int:
        return len(self.angles)

    def cast(self, model: mujoco.MjModel, data: mujoco.MjData, origin: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """Distances (m) along each ray from ``origin`` (world, m) for a base rotation matrix.

        ``rotation`` maps base-frame vectors to the world frame (``xmat`` reshaped 3x3).
        """
        return self.cast_many([model], [data], np.reshape(origin, (1, 3)), np.reshape(rotation, (1, 3, 3)))[0]

    def cast_many(self, models, datas, origins: np.ndarray, rotations: np.ndarray) -> np.ndarray:
        """``cast`` for many robots, each in its own model and data: distances ``(n, n_rays)``
        from ``origins`` ``(n, 3)`` for base rotations ``(n, 3, 3)``. The directions and the
        range test are computed once for the batch; only ``mj_multiRay`` runs per robot.
        Each row equals what ``cast`` gives for that robot alone."""
        n = len(datas)
        vec = np.matmul(self.directions_body, np.swapaxes(np.reshape(rotations, (n, 3, 3)), 1, 2))
        vec = np.ascontiguousarray(vec).reshape(n, -1)
        origins = np.ascontiguousarray(origins, dtype=np.float64)
        dist = np.empty((n, self.n_rays), dtype=np.float64)
        geomid = np.empty((n, self.n_rays), dtype=np.int32)
        for i in range(n):
            mujoco.mj_multiRay(
                models[i],
                datas[i],
                origins[i],
                vec[i],
                self._geomgroup,
                1,
                -1,
                geomid[i],
                dist[i],
                None,
                self.n_rays,
                self.max_distance,
            )
        # mj_multiRay's cutoff prunes geoms by bounding sphere only (never the infinite plane),
        # so the range is enforced here too.
        dist[(geomid < 0) | (dist > self.max_distance)] = NO_HIT
        return dist
