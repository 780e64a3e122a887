"""Terrains as data, and one arena that turns them into box geoms.

The paper trains on flat ground, a step, a ramp and stairs (Sec. II-C-3: ramp
inclinations 5.7-11.3 deg, step and riser heights 10-20 cm, stair treads 30 cm)
and tests on three unseen terrains (Sec. III): barriers of square section 10, 15
and 20 cm, ditches between 15 cm high platforms with gaps of 5-40 cm, and two
blocks of "alternating" stairs whose treads vary between 20 and 55 cm.

Frames and units
----------------
World frame, metres and radians (ramp slopes are *configured* in degrees).
+x is forward, +y left, +z up; the ground plane is z = 0. The robot spawns at
(0, 0) facing +x and every course lies ahead of it: its first obstacle edge is at
``start_x`` (sampled per episode from the ``start_x`` range of the config). Boxes
span ``y`` in [-half_width, +half_width], wide enough that lateral drift does not
walk off the side.

Terrain as data
---------------
:func:`generate_terrain` draws one :class:`TerrainSpec` from a seeded RNG and the
kind's block of the terrain config (``conf/terrain/paper.yaml``, mounted at
``env.terrain``; that file is the single source of truth for every number, and the
defaults in :data:`DEFAULT_CONFIG` are only the documented fallback, equal to it).
A spec is a tuple of :class:`Box` es plus goal x coordinates; it knows its own
surface (:meth:`TerrainSpec.height_at`), so tests, plots and metrics never need
a simulator. Every box stands on (or reaches below) the floor, so a course has no
overhangs and ``height_at`` is the height of the walkable surface.

The geom pool
-------------
:class:`TerrainArena` compiles a ground plane and a fixed pool of ``max_boxes``
box geoms once. :meth:`TerrainArena.apply` moves and resizes pool boxes to match
a spec and parks the unused ones at x = -100 m, z = -10 m (below the plane) with
a 1 mm half-size; static world geoms never collide with each other, so parked
boxes cost nothing but a broadphase entry. A new terrain per episode therefore
never recompiles the model (recompiling costs ~40 ms per reset, ``apply`` ~1 ms).

Changing a geom after compilation leaves four derived quantities stale, and
MuJoCo trusts all of them:

* ``geom_sameframe``: the compiler marks a geom whose orientation equals its
  body's (every parked box: identity), and kinematics then copies the body's
  rotation instead of reading ``geom_quat``, so a ramp box would lie flat,
* ``geom_rbound`` (bounding-sphere radius, broadphase and ray pruning),
* ``geom_aabb`` (local-frame AABB: centre and half-sizes, shape (ngeom, 6)),
* the world body's bounding-volume hierarchy ``bvh_aabb`` (midphase: with a stale
  hierarchy a foot falls *through* a moved box, because the tree still says the
  box is where the compiler saw it).

``apply`` rewrites all four: the first three per box, the hierarchy by refitting
each node's box bottom-up over the compiled tree topology (every node again
bounds its children; the split is no longer optimal, which costs nothing with
~30 boxes). It also writes ``geom_xpos``/``geom_xmat`` in ``physics.data`` so rays
agree with the new terrain before the next ``physics.forward()``.

A MuJoCo ray cast ignores a plane outside its rendered half-size, so the ground
plane must extend past the farthest goal: :func:`validate_terrain_config` checks
``ground_size`` against the worst case of the config.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import numbers
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import mujoco
import numpy as np
from dm_control import composer

__all__ = [
    "Box",
    "TerrainSpec",
    "TERRAIN_KINDS",
    "TRAINING_TERRAINS",
    "UNSEEN_TERRAINS",
    "DEFAULT_CONFIG",
    "MAX_HEIGHT",
    "GROUND_CLEARANCE",
    "generate_terrain",
    "generate_terrain_from_config",
    "validate_terrain_config",
    "max_boxes_needed",
    "TerrainArena",
]

TERRAIN_KINDS = (
    "flat",
    "step",
    "ramp",
    "stairs",
    "barriers",
    "ditches",
    "alternating_stairs",
)
TRAINING_TERRAINS = TERRAIN_KINDS[:4]
UNSEEN_TERRAINS = TERRAIN_KINDS[4:]

MAX_HEIGHT = 0.5
"""Largest single step, riser, platform or barrier height (m) the generators build.

ANYmal B's leg is ~0.4 m long; the paper's hardest riser is 0.2 m ("50% leg length").
"""

GROUND_CLEARANCE = 3.0
"""Plane (m) required beyond the farthest goal, so forward depth rays still hit ground."""

# Fallback values, documented equal to conf/terrain/paper.yaml (a test pins this).
DEFAULT_CONFIG: dict[str, Any] = {
    "max_boxes": 32,
    "half_width": 2.0,
    "friction": 1.0,
    "ground_size": [50.0, 50.0],
    "start_x": [1.0, 2.0],
    "goal_margin": 0.5,
    "flat": {},
    "step": {"height": [0.10, 0.20], "platform_length": 2.0},
    "ramp": {"slope_deg": [5.7, 11.3], "ramp_length": 1.5, "plateau_length": 1.0},
    "stairs": {"riser": [0.10, 0.20], "tread": 0.30, "n_steps": 4, "landing_length": 1.0},
    "barriers": {"sizes": [0.10, 0.15, 0.20], "spacing": 1.5, "shuffle": False},
    "ditches": {
        "height": 0.15,
        "gaps": [0.05, 0.10, 0.15, 0.20, 0.30, 0.40],
        "platform_length": 0.8,
        "shuffle": False,
    },
    "alternating_stairs": {
        "riser": [0.10, 0.20],
        "tread": [0.20, 0.55],
        "n_steps": 4,
        "landing_length": 1.0,
        "block_gap": 1.0,
    },
}
_SETTINGS = ("max_boxes", "half_width", "friction", "ground_size", "start_x", "goal_margin")

_PARK_POS = (-100.0, 0.0, -10.0)
_PARK_HALF = 1e-3


# --------------------------------------------------------------------------- data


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


# ------------------------------------------------------------- parameter schema


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _is_sequence(v) -> bool:
    return isinstance(v, Sequence) and not isinstance(v, (str, bytes))


def _number(v, path, *, low=None, high=None, low_open=False, what="") -> float:
    if not _is_number(v):
        raise ValueError(f"{path}: expected a number{what}, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"{path}: expected a finite number{what}, got {v!r}")
    if low is not None and (v < low or (low_open and v == low)):
        raise ValueError(f"{path}: {v!r} is out of range; allowed{what}")
    if high is not None and v > high:
        raise ValueError(f"{path}: {v!r} is out of range; allowed{what}")
    return v


def _length(v, path) -> float:
    return _number(v, path, low=0.0, low_open=True, what=" length > 0 m")


def _nonneg_length(v, path) -> float:
    return _number(v, path, low=0.0, what=" length >= 0 m")


def _height(v, path) -> float:
    return _number(v, path, low=0.0, low_open=True, high=MAX_HEIGHT, what=f" height in (0, {MAX_HEIGHT}] m")


def _range_of(check, what):
    """A [low, high] pair (or one number meaning [v, v]) whose ends pass ``check``."""

    def parse(v, path):
        pair = [v, v] if _is_number(v) else v
        if not _is_sequence(pair) or len(pair) != 2:
            raise ValueError(f"{path}: expected [low, high] ({what}) or one number, got {v!r}")
        low, high = (check(e, path) for e in pair)
        if low > high:
            raise ValueError(f"{path}: low {low!r} > high {high!r} in {list(pair)!r}; need low <= high")
        return (low, high)

    return parse


def _list_of(check, what):
    def parse(v, path):
        if not _is_sequence(v) or len(v) == 0:
            raise ValueError(f"{path}: expected a non-empty list of {what}, got {v!r}")
        return tuple(check(e, f"{path}[{i}]") for i, e in enumerate(v))

    return parse


def _count(v, path) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 1:
        raise ValueError(f"{path}: expected an integer >= 1, got {v!r}")
    return int(v)


def _flag(v, path) -> bool:
    if not isinstance(v, (bool, np.bool_)):
        raise ValueError(f"{path}: expected true or false, got {v!r}")
    return bool(v)


def _slope(v, path) -> float:
    return _number(v, path, low=0.0, low_open=True, high=45.0, what=" slope in (0, 45] deg")


_PARAM_RULES: dict[str, dict[str, Callable]] = {
    "flat": {},
    "step": {"height": _range_of(_height, "m"), "platform_length": _length},
    "ramp": {
        "slope_deg": _range_of(_slope, "deg"),
        "ramp_length": _length,
        "plateau_length": _nonneg_length,
    },
    "stairs": {
        "riser": _range_of(_height, "m"),
        "tread": _length,
        "n_steps": _count,
        "landing_length": _length,
    },
    "barriers": {
        "sizes": _list_of(_height, "square-section sizes in m"),
        "spacing": _nonneg_length,
        "shuffle": _flag,
    },
    "ditches": {
        "height": _height,
        "gaps": _list_of(_length, "gap widths in m"),
        "platform_length": _length,
        "shuffle": _flag,
    },
    "alternating_stairs": {
        "riser": _range_of(_height, "m"),
        "tread": _range_of(_length, "m"),
        "n_steps": _count,
        "landing_length": _length,
        "block_gap": _nonneg_length,
    },
}

_SETTING_RULES: dict[str, Callable] = {
    "max_boxes": _count,
    "half_width": _length,
    "friction": lambda v, path: _number(v, path, low=0.0, low_open=True, what=" friction > 0"),
    "ground_size": lambda v, path: tuple(
        _length(e, f"{path}[{i}]") for i, e in enumerate(_pair(v, path, "[x half-size, y half-size] in m"))
    ),
    "start_x": _range_of(_nonneg_length, "m"),
    "goal_margin": _nonneg_length,
}


def _pair(v, path, what):
    if not _is_sequence(v) or len(v) != 2:
        raise ValueError(f"{path}: expected {what}, got {v!r}")
    return v


def _unknown_key(path: str, key, allowed) -> ValueError:
    allowed = sorted(allowed)
    close = difflib.get_close_matches(str(key), allowed, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return ValueError(f"{path}: unknown key {key!r}{hint}; allowed: {', '.join(allowed) or 'none'}")


def _check_kind(kind: str) -> None:
    if kind not in TERRAIN_KINDS:
        raise ValueError(f"unknown terrain kind {kind!r}; allowed kinds: {', '.join(TERRAIN_KINDS)}")


def _resolve_params(kind: str, params: Mapping | None, path: str | None = None) -> dict[str, Any]:
    """The kind's parameters: config values checked and parsed over the defaults."""
    _check_kind(kind)
    path = path or f"terrain.{kind}"
    params = {} if params is None else params
    if not isinstance(params, Mapping):
        raise ValueError(f"{path}: expected a mapping of parameters, got {params!r}")
    rules = _PARAM_RULES[kind]
    for key in params:
        if key not in rules:
            raise _unknown_key(path, key, rules)
    merged = {**DEFAULT_CONFIG[kind], **params}
    return {key: rule(merged[key], f"{path}.{key}") for key, rule in rules.items()}


def _resolve_settings(cfg: Mapping) -> dict[str, Any]:
    merged = {key: cfg.get(key, DEFAULT_CONFIG[key]) for key in _SETTINGS}
    return {key: _SETTING_RULES[key](merged[key], f"terrain.{key}") for key in _SETTINGS}


# ---------------------------------------------------------------- generators


@dataclasses.dataclass
class _Course:
    params: dict[str, float]
    boxes: list[Box]
    checkpoints: dict[str, float]  # x before the goal margin; must hold "end"


def _column(x0: float, x1: float, top: float, half_width: float) -> Box:
    """A box standing on the floor from x0 to x1 with its top at ``top``."""
    return Box(((x0 + x1) / 2, 0.0, top / 2), ((x1 - x0) / 2, half_width, top / 2))


def _flat(rng, p, x0, hw) -> _Course:
    return _Course({}, [], {"end": -math.inf})


def _step(rng, p, x0, hw) -> _Course:
    height = float(rng.uniform(*p["height"]))
    x1 = x0 + p["platform_length"]
    return _Course({"height": height}, [_column(x0, x1, height, hw)], {"end": x1})


def _ramp_box(x_foot: float, length: float, height: float, up: bool, hw: float) -> Box:
    """A pitched box whose top face is exactly the incline.

    The incline runs from ground level at x_foot to ``height`` at x_foot + length
    (``up``), or from ``height`` at x_foot down to the ground (not ``up``). The box
    is ``height / cos(slope)`` thick, so its bottom face meets the floor under the
    high end: the whole wedge under the incline is solid, and the parts of the box
    beyond the incline lie under the floor or under the neighbouring plateau.
    """
    slope = math.atan2(height, length)
    half_len = math.hypot(length, height) / 2
    half_thick = height / math.cos(slope) / 2
    # Top-face normal: (-sin, cos) for an up-ramp, (+sin, cos) for a down-ramp.
    nx = -math.sin(slope) if up else math.sin(slope)
    nz = math.cos(slope)
    center = (x_foot + length / 2 - half_thick * nx, 0.0, height / 2 - half_thick * nz)
    return Box(center, (half_len, hw, half_thick), pitch=-slope if up else slope)


def _ramp(rng, p, x0, hw) -> _Course:
    slope_deg = float(rng.uniform(*p["slope_deg"]))
    length, plateau = p["ramp_length"], p["plateau_length"]
    height = length * math.tan(math.radians(slope_deg))
    x_top, x_down = x0 + length, x0 + length + plateau
    boxes = [_ramp_box(x0, length, height, True, hw)]
    if plateau > 0:
        boxes.append(_column(x_top, x_down, height, hw))
    boxes.append(_ramp_box(x_down, length, height, False, hw))
    return _Course({"slope_deg": slope_deg, "height": height}, boxes, {"end": x_down + length})


def _stair_block(x0, riser, treads_up, landing, treads_down, hw) -> tuple[list[Box], float]:
    """Up ``n`` risers, a landing on top of the n-th, down ``n`` risers.

    ``treads_up``/``treads_down`` hold the n - 1 treads between risers. Step k
    (k = 1..n) is a column from the floor to k * riser, so there are no gaps.
    """
    n = len(treads_up) + 1
    boxes, x = [], x0
    for k, tread in enumerate(treads_up, start=1):
        boxes.append(_column(x, x + tread, k * riser, hw))
        x += tread
    boxes.append(_column(x, x + landing, n * riser, hw))
    x += landing
    for k, tread in zip(range(n - 1, 0, -1), treads_down):
        boxes.append(_column(x, x + tread, k * riser, hw))
        x += tread
    return boxes, x


def _stairs(rng, p, x0, hw) -> _Course:
    riser = float(rng.uniform(*p["riser"]))
    treads = [p["tread"]] * (p["n_steps"] - 1)
    boxes, x_end = _stair_block(x0, riser, treads, p["landing_length"], treads, hw)
    return _Course({"riser": riser}, boxes, {"end": x_end})


def _barriers(rng, p, x0, hw) -> _Course:
    sizes = list(p["sizes"])
    if p["shuffle"]:
        sizes = [sizes[i] for i in rng.permutation(len(sizes))]
    boxes, x = [], x0
    for size in sizes:
        boxes.append(_column(x, x + size, size, hw))  # square section: height = x-length
        x += size + p["spacing"]
    return _Course({}, boxes, {"end": x - p["spacing"]})


def _ditches(rng, p, x0, hw) -> _Course:
    gaps = list(p["gaps"])
    if p["shuffle"]:
        gaps = [gaps[i] for i in rng.permutation(len(gaps))]
    length, height = p["platform_length"], p["height"]
    boxes, x = [_column(x0, x0 + length, height, hw)], x0 + length
    for gap in gaps:
        x += gap  # the ditch goes down to the floor, z = 0
        boxes.append(_column(x, x + length, height, hw))
        x += length
    return _Course({}, boxes, {"end": x})


def _alternating_stairs(rng, p, x0, hw) -> _Course:
    riser = float(rng.uniform(*p["riser"]))
    n = p["n_steps"]
    boxes, x, checkpoints = [], x0, {}
    treads_all = []
    for block in ("first_block", "end"):
        treads = [float(t) for t in rng.uniform(*p["tread"], size=2 * (n - 1))]
        treads_all += treads
        block_boxes, x = _stair_block(x, riser, treads[: n - 1], p["landing_length"], treads[n - 1 :], hw)
        boxes += block_boxes
        checkpoints[block] = x
        x += p["block_gap"]
    params = {"riser": riser}
    if treads_all:
        params.update(tread_min=min(treads_all), tread_max=max(treads_all))
    return _Course(params, boxes, checkpoints)


_GENERATORS: dict[str, Callable[..., _Course]] = {
    "flat": _flat,
    "step": _step,
    "ramp": _ramp,
    "stairs": _stairs,
    "barriers": _barriers,
    "ditches": _ditches,
    "alternating_stairs": _alternating_stairs,
}

# Worst case of a resolved parameter block: (number of boxes, course length in m).
_WORST_CASE: dict[str, Callable[[dict], tuple[int, float]]] = {
    "flat": lambda p: (0, 0.0),
    "step": lambda p: (1, p["platform_length"]),
    "ramp": lambda p: (
        3 if p["plateau_length"] > 0 else 2,
        2 * p["ramp_length"] + p["plateau_length"],
    ),
    "stairs": lambda p: (
        2 * p["n_steps"] - 1,
        2 * (p["n_steps"] - 1) * p["tread"] + p["landing_length"],
    ),
    "barriers": lambda p: (len(p["sizes"]), sum(p["sizes"]) + p["spacing"] * (len(p["sizes"]) - 1)),
    "ditches": lambda p: (
        len(p["gaps"]) + 1,
        (len(p["gaps"]) + 1) * p["platform_length"] + sum(p["gaps"]),
    ),
    "alternating_stairs": lambda p: (
        2 * (2 * p["n_steps"] - 1),
        2 * (2 * (p["n_steps"] - 1) * p["tread"][1] + p["landing_length"]) + p["block_gap"],
    ),
}


def generate_terrain(
    kind: str,
    rng,
    params: Mapping | None = None,
    *,
    start_x=DEFAULT_CONFIG["start_x"],
    half_width: float = DEFAULT_CONFIG["half_width"],
    goal_margin: float = DEFAULT_CONFIG["goal_margin"],
) -> TerrainSpec:
    """Draws one course of ``kind``.

    Args:
      kind: one of :data:`TERRAIN_KINDS`.
      rng: ``np.random.Generator`` (or a legacy ``np.random.RandomState``, as a
        composer task's ``random_state``). Draws ``start_x`` first, then the kind's
        parameters, so equal seeds give equal specs.
      params: the kind's block of the terrain config (missing keys take the
        defaults of ``conf/terrain/paper.yaml``). Ranges are ``[low, high]`` and
        sampled uniformly; one number fixes the value.
      start_x: ``[low, high]`` (m) of the first obstacle edge, or one number.
      half_width: lateral half-extent (m) of every box.
      goal_margin: metres added past the end of a course (and of the first block
        of alternating stairs) for the goal x coordinates.

    Raises:
      ValueError: unknown kind (the message lists the allowed ones) or bad params.
    """
    _check_kind(kind)
    p = _resolve_params(kind, params)
    start_range = _SETTING_RULES["start_x"](start_x, "start_x")
    half_width = _SETTING_RULES["half_width"](half_width, "half_width")
    goal_margin = _SETTING_RULES["goal_margin"](goal_margin, "goal_margin")
    x0 = float(rng.uniform(*start_range))
    course = _GENERATORS[kind](rng, p, x0, half_width)
    goals = {name: float(x) + goal_margin for name, x in course.checkpoints.items()}
    return TerrainSpec(
        kind=kind,
        params={k: float(v) for k, v in course.params.items()},
        boxes=tuple(course.boxes),
        goals=goals,
        start_x=x0,
    )


def generate_terrain_from_config(kind: str, rng, cfg: Mapping) -> TerrainSpec:
    """:func:`generate_terrain` with everything taken from a whole terrain config.

    ``cfg`` is the ``env.terrain`` block (``conf/terrain/paper.yaml``); missing keys
    fall back to :data:`DEFAULT_CONFIG`.
    """
    _check_kind(kind)
    settings = _resolve_settings(cfg)
    return generate_terrain(
        kind,
        rng,
        cfg.get(kind),
        start_x=settings["start_x"],
        half_width=settings["half_width"],
        goal_margin=settings["goal_margin"],
    )


def max_boxes_needed(cfg: Mapping, kinds: Sequence[str] = TERRAIN_KINDS) -> dict[str, int]:
    """The worst-case number of boxes per kind for this config."""
    return {kind: _WORST_CASE[kind](_resolve_params(kind, cfg.get(kind)))[0] for kind in kinds}


def validate_terrain_config(cfg: Mapping) -> dict[str, Any]:
    """Checks a whole terrain config before any simulation.

    Catches unknown keys (a kind block or a parameter inside one, with a
    "did you mean" hint), ranges with low > high, negative or zero sizes, heights
    outside (0, :data:`MAX_HEIGHT`] m, a config whose worst case needs more boxes
    than ``max_boxes``, and a ground plane shorter than the farthest goal plus
    :data:`GROUND_CLEARANCE` (rays miss a plane beyond its half-size).

    Returns:
      The resolved config: every setting and kind block, defaults filled in.

    Raises:
      ValueError: naming the bad key and value and what is allowed.
    """
    if not isinstance(cfg, Mapping):
        raise ValueError(f"terrain: expected a mapping, got {cfg!r}")
    for key in cfg:
        if key not in _SETTINGS and key not in TERRAIN_KINDS:
            raise _unknown_key("terrain", key, (*_SETTINGS, *TERRAIN_KINDS))
    resolved = _resolve_settings(cfg)
    start_hi = resolved["start_x"][1]
    for kind in TERRAIN_KINDS:
        p = _resolve_params(kind, cfg.get(kind))
        resolved[kind] = p
        n_boxes, length = _WORST_CASE[kind](p)
        if n_boxes > resolved["max_boxes"]:
            raise ValueError(
                f"terrain.{kind}: needs up to {n_boxes} boxes but terrain.max_boxes = "
                f"{resolved['max_boxes']}; raise max_boxes to >= {n_boxes} or shrink the course"
            )
        reach = start_hi + length + resolved["goal_margin"] + GROUND_CLEARANCE
        if kind != "flat" and reach > resolved["ground_size"][0]:
            raise ValueError(
                f"terrain.ground_size: x half-size {resolved['ground_size'][0]!r} m is too short for "
                f"terrain.{kind}, whose farthest goal + {GROUND_CLEARANCE} m reaches x = {reach:.2f} m"
            )
    if resolved["ground_size"][1] < resolved["half_width"]:
        raise ValueError(
            f"terrain.ground_size: y half-size {resolved['ground_size'][1]!r} m is narrower than "
            f"terrain.half_width = {resolved['half_width']!r} m"
        )
    return resolved


# ------------------------------------------------------------------- arena


def _refit_body_bvh(model, body: int) -> None:
    """Recomputes ``bvh_aabb`` of ``body``'s geom hierarchy from the current geoms.

    Keeps the compiled tree topology; leaves get the AABB (in the body's inertial
    frame, as the compiler uses) of their geom's local AABB, internal nodes the
    union of their children, processed deepest level first.
    """
    num = int(model.body_bvhnum[body])
    if num == 0:
        return
    nodes = slice(int(model.body_bvhadr[body]), int(model.body_bvhadr[body]) + num)
    child, nodeid, depth = model.bvh_child[nodes], model.bvh_nodeid[nodes], model.bvh_depth[nodes]
    aabb = np.array(model.bvh_aabb[nodes])
    leaf = nodeid >= 0
    geoms = nodeid[leaf]
    # Geom pose in the body's inertial frame.
    rot_i = _quat_to_mat(model.body_iquat[body][None])[0]
    rot_g = _quat_to_mat(model.geom_quat[geoms])
    rot = np.einsum("ji,njk->nik", rot_i, rot_g)  # R_i^T R_g
    pos = (model.geom_pos[geoms] - model.body_ipos[body]) @ rot_i
    local = model.geom_aabb[geoms]
    aabb[leaf, :3] = pos + np.einsum("nij,nj->ni", rot, local[:, :3])
    aabb[leaf, 3:] = np.einsum("nij,nj->ni", np.abs(rot), local[:, 3:])
    for level in range(int(depth.max()), -1, -1):
        sel = np.flatnonzero((depth == level) & ~leaf)
        if sel.size == 0:
            continue
        left, right = aabb[child[sel, 0]], aabb[child[sel, 1]]
        low = np.minimum(left[:, :3] - left[:, 3:], right[:, :3] - right[:, 3:])
        high = np.maximum(left[:, :3] + left[:, 3:], right[:, :3] + right[:, 3:])
        aabb[sel, :3] = (low + high) / 2
        aabb[sel, 3:] = (high - low) / 2
    model.bvh_aabb[nodes] = aabb


def _quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions (w, x, y, z) -> (n, 3, 3) rotation matrices."""
    quat = np.asarray(quat, dtype=float).reshape(-1, 4)
    out = np.empty((len(quat), 9))
    for q, m in zip(quat, out):  # MuJoCo's own conversion: a C call per quaternion
        mujoco.mju_quat2Mat(m, q)
    return out.reshape(-1, 3, 3)


class TerrainArena(composer.Arena):
    """Ground plane plus a fixed pool of box geoms that :meth:`apply` reshapes.

    Geoms (world body, all static): ``"ground"`` (plane at z = 0) and
    ``"terrain_box_0"`` ... ``"terrain_box_{max_boxes-1}"``. Box ``k`` of a spec goes
    to pool box ``k``; the rest are parked below the floor. See the module
    docstring for why the pool keeps ``geom_sameframe``, ``geom_rbound``,
    ``geom_aabb`` and the world BVH in step.

    A composer Task calls :meth:`apply` from ``initialize_episode`` (after any
    recompile, which would park the pool again); with
    ``recompile_mjcf_every_episode=False`` the model is compiled once and
    ``physics.reset()`` keeps the applied terrain.

    Example::

        arena = TerrainArena.from_config(cfg.env.terrain)
        physics = mjcf.Physics.from_mjcf_model(arena.mjcf_model)
        arena.apply(physics, generate_terrain_from_config("stairs", rng, cfg.env.terrain))
    """

    def _build(
        self,
        max_boxes: int = DEFAULT_CONFIG["max_boxes"],
        ground_size=DEFAULT_CONFIG["ground_size"],
        friction: float = DEFAULT_CONFIG["friction"],
        name: str = "terrain",
    ):
        """Builds the arena.

        Args:
          max_boxes: pool size; the largest number of boxes one spec may use.
          ground_size: (x, y) half-size (m) of the ground plane; rays miss the
            plane beyond it.
          friction: sliding friction of the ground and boxes (torsional and rolling
            stay MuJoCo's defaults). A geom of higher ``priority`` (ANYmal's feet,
            priority 1) imposes its own friction instead.
          name: MJCF model name.
        """
        super()._build(name=name)
        self._max_boxes = _count(max_boxes, "max_boxes")
        friction = [float(friction), 0.005, 0.0001]
        root = self._mjcf_root
        root.visual.headlight.set_attributes(ambient=[0.4] * 3, diffuse=[0.6] * 3, specular=[0.1] * 3)
        root.asset.add(
            "texture", name="skybox", type="skybox", builtin="gradient",
            rgb1=[0.4, 0.6, 0.8], rgb2=[0.0, 0.0, 0.0], width=128, height=128,
        )
        grid = root.asset.add(
            "texture", name="grid", type="2d", builtin="checker", width=128, height=128,
            rgb1=[0.2, 0.3, 0.4], rgb2=[0.1, 0.2, 0.3], mark="edge", markrgb=[0.8, 0.8, 0.8],
        )
        ground_material = root.asset.add(
            "material", name="grid", texture=grid, texrepeat=[2, 2], texuniform=True, reflectance=0.2
        )
        # Two alternating shades so that adjacent steps stay distinguishable in videos.
        shades = ([0.72, 0.62, 0.50, 1.0], [0.62, 0.53, 0.43, 1.0])
        box_materials = [
            root.asset.add("material", name=f"terrain_box_{i}", rgba=rgba) for i, rgba in enumerate(shades)
        ]
        root.worldbody.add(
            "light", name="sun", directional=True, pos=[0, 0, 10], dir=[0.3, 0.2, -1.0],
            diffuse=[0.6] * 3, specular=[0.1] * 3, castshadow=True,
        )
        self._ground = root.worldbody.add(
            "geom", name="ground", type="plane", size=[*map(float, ground_size), 0.25],
            material=ground_material, friction=friction,
        )
        self._boxes = tuple(
            root.worldbody.add(
                "geom", name=f"terrain_box_{k}", type="box", pos=_PARK_POS, size=[_PARK_HALF] * 3,
                material=box_materials[k % 2], rgba=shades[k % 2], friction=friction,
            )
            for k in range(self._max_boxes)
        )
        self._spec: TerrainSpec | None = None

    @classmethod
    def from_config(cls, cfg: Mapping) -> "TerrainArena":
        """An arena sized by a terrain config (validated first)."""
        resolved = validate_terrain_config(cfg)
        return cls(max_boxes=resolved["max_boxes"], ground_size=resolved["ground_size"],
                   friction=resolved["friction"])

    @property
    def max_boxes(self) -> int:
        return self._max_boxes

    @property
    def ground_geom(self):
        """The plane's MJCF element."""
        return self._ground

    @property
    def box_geoms(self) -> tuple:
        """The pool's MJCF box elements, in spec order."""
        return self._boxes

    @property
    def ground_geoms(self) -> tuple:
        """Every terrain geom (plane and pool boxes), e.g. for "body touches ground"."""
        return (self._ground, *self._boxes)

    @property
    def spec(self) -> TerrainSpec | None:
        """The spec last applied through this arena (None before the first)."""
        return self._spec

    def apply(self, physics, spec: TerrainSpec) -> None:
        """Moves and resizes the pool boxes to build ``spec`` in ``physics``.

        Writes ``geom_pos``, ``geom_quat``, ``geom_size``, ``geom_rbound``,
        ``geom_aabb``, ``geom_sameframe`` and the world body's ``bvh_aabb`` in the model, and
        ``geom_xpos``/``geom_xmat`` in the data; never recompiles.

        Raises:
          ValueError: the spec has more boxes than the pool.
        """
        n_used = len(spec.boxes)
        if n_used > self._max_boxes:
            raise ValueError(
                f"terrain {spec.kind!r} has {n_used} boxes but the arena's pool holds "
                f"max_boxes = {self._max_boxes}"
            )
        model, data = physics.model.ptr, physics.data.ptr
        ids = np.asarray(physics.bind(self._boxes).element_id)
        pos = np.tile(_PARK_POS, (self._max_boxes, 1))
        size = np.full((self._max_boxes, 3), _PARK_HALF)
        quat = np.tile((1.0, 0.0, 0.0, 0.0), (self._max_boxes, 1))
        for k, box in enumerate(spec.boxes):
            pos[k], size[k], quat[k] = box.center, box.half_size, box.quat
        model.geom_pos[ids] = pos
        model.geom_quat[ids] = quat
        model.geom_size[ids] = size
        model.geom_rbound[ids] = np.linalg.norm(size, axis=1)
        model.geom_aabb[ids] = np.hstack([np.zeros_like(size), size])
        # The compiler flags a geom whose frame matches its body's (a parked box has
        # the world's rotation) and kinematics then copies the body's pose instead of
        # reading geom_quat: clear the flag so pitched boxes stay pitched.
        model.geom_sameframe[ids] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE
        # The pool lives in the world body, whose frame is the world frame.
        data.geom_xpos[ids] = pos
        data.geom_xmat[ids] = _quat_to_mat(quat).reshape(-1, 9)
        for body in np.unique(model.geom_bodyid[ids]):
            _refit_body_bvh(model, int(body))
        self._spec = spec
