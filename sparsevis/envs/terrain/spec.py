"""Terrain as data: the kinds, :class:`Box` and :class:`TerrainSpec` with its surface.

:func:`generate_terrain` draws one :class:`TerrainSpec` from a seeded RNG and the
kind's block of the terrain config (``conf/terrain/paper.yaml``, mounted at
``env.terrain``; that file is the single source of truth for every number, and the
schema's defaults, :data:`DEFAULT_CONFIG`, are only the documented fallback, equal to it).
The kinds and their parameters are the dataclasses of ``sparsevis.schema.terrain``.
A spec is a tuple of :class:`Box` es plus goal x coordinates; it knows its own
surface (:meth:`TerrainSpec.height_at`), so tests, plots and metrics never need
a simulator. Every box stands on (or reaches below) the floor, so a course has no
overhangs and ``height_at`` is the height of the walkable surface.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from sparsevis.schema.terrain import KINDS, MAX_HEIGHT  # noqa: F401 - MAX_HEIGHT re-exported

TERRAIN_KINDS = tuple(KINDS)  # flat, step, ramp, stairs, barriers, ditches, alternating_stairs
TRAINING_TERRAINS = TERRAIN_KINDS[:4]
UNSEEN_TERRAINS = TERRAIN_KINDS[4:]


@dataclasses.dataclass(frozen=True)
class Box:
    """One box of a course, in the world frame.

    Attributes:
      center: (x, y, z) of the box centre, m.
      half_size: half extents (along x, y, z of the box frame), m, all > 0.
      pitch: rotation about +y, rad (right-handed: positive pitch lowers the +x
        end). An up-ramp rising along +x has ``pitch = -slope``.
    """

    center: tuple[float, float, float]
    half_size: tuple[float, float, float]
    pitch: float = 0.0

    def __post_init__(self):
        center = tuple(float(v) for v in self.center)
        half = tuple(float(v) for v in self.half_size)
        if len(center) != 3 or len(half) != 3:
            raise ValueError(f"Box needs 3 centre and 3 half-size values, got {center}, {half}")
        if min(half) <= 0:
            raise ValueError(f"Box half_size must be > 0, got {half}")
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "half_size", half)
        object.__setattr__(self, "pitch", float(self.pitch))

    @property
    def quat(self) -> tuple[float, float, float, float]:
        """Orientation as a MuJoCo quaternion (w, x, y, z)."""
        return (math.cos(self.pitch / 2), 0.0, math.sin(self.pitch / 2), 0.0)

    def corners_xz(self) -> np.ndarray:
        """The box's x-z cross-section corners, (4, 2), in order around the rectangle."""
        cx, _, cz = self.center
        a, _, c = self.half_size
        cos, sin = math.cos(self.pitch), math.sin(self.pitch)
        local = np.array([[-a, c], [a, c], [a, -c], [-a, -c]])  # top-front, top-back, ...
        # Rotation about +y: x' = cos*u + sin*w, z' = -sin*u + cos*w.
        return np.stack(
            [cx + cos * local[:, 0] + sin * local[:, 1], cz - sin * local[:, 0] + cos * local[:, 1]],
            axis=1,
        )


@dataclasses.dataclass(frozen=True)
class TerrainSpec:
    """One episode's course: what to build and where success lies.

    Attributes:
      kind: one of :data:`TERRAIN_KINDS`.
      params: the scalar parameters sampled for this episode, e.g.
        ``{"height": 0.15}`` for a step (empty where nothing is sampled but
        ``start_x``).
      boxes: the boxes to build, world frame.
      goals: x coordinates (m) a robot base must pass for success. Always has
        ``"end"`` = end of the course + ``goal_margin``; alternating stairs also
        ``"first_block"``. On flat ground ``"end"`` is ``-inf``: there is no course,
        so success is not falling (forward, backward or sideways commands alike).
      start_x: x (m) of the first obstacle edge (for flat, where it would be).
    """

    kind: str
    params: dict[str, float]
    boxes: tuple[Box, ...]
    goals: dict[str, float]
    start_x: float

    @functools.cached_property
    def _geometry(self):
        if not self.boxes:
            return None
        corners = np.stack([b.corners_xz() for b in self.boxes])  # (B, 4, 2)
        p, q = corners, np.roll(corners, -1, axis=1)  # edges p -> q, (B, 4, 2)
        yc = np.array([b.center[1] for b in self.boxes])
        hy = np.array([b.half_size[1] for b in self.boxes])
        return p, q, yc, hy

    def height_at(self, x, y=0.0) -> np.ndarray:
        """Height (m) of the walkable surface at world (x, y), vectorised.

        The maximum over the boxes covering (x, y) of their top surface (exact for
        pitched ramp boxes), and 0 on bare ground. ``x`` and ``y`` broadcast.
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        x, y = np.broadcast_arrays(x, y)
        geometry = self._geometry
        if geometry is None:
            return np.zeros(x.shape)
        p, q, yc, hy = geometry
        px, pz, qx, qz = p[..., 0], p[..., 1], q[..., 0], q[..., 1]
        dx = qx - px
        sloped = np.abs(dx) > 1e-12  # vertical edges never hold the top of a section
        xe = x[..., None, None]
        within = sloped & (xe >= np.minimum(px, qx)) & (xe <= np.maximum(px, qx))
        t = (xe - px) / np.where(sloped, dx, 1.0)
        z = np.where(within, pz + t * (qz - pz), -np.inf)
        top = z.max(axis=-1)  # upper envelope of each box's x-z section, (..., B)
        top = np.where(np.abs(y[..., None] - yc) <= hy, top, -np.inf)
        return np.maximum(0.0, top.max(axis=-1))

    @property
    def obstacle_x_range(self) -> tuple[float, float]:
        """(first, last) x (m) of the course's boxes; ``(start_x, start_x)`` on flat.

        Every generator puts the first obstacle edge at ``start_x``: evaluation marks
        "the time the fore legs reach the first step" when they pass ``[0]``.
        """
        geometry = self._geometry
        if geometry is None:
            return (self.start_x, self.start_x)
        xs = geometry[0][..., 0]
        return (float(xs.min()), float(xs.max()))
