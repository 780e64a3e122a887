"""One generator per terrain kind, with its worst case, and the whole-config check.

A generator draws one course from a resolved parameter block (:mod:`.schema`); its worst
case (:data:`_WORST_CASE`: number of boxes, course length) sizes the arena's pool and the
ground plane, which :func:`validate_terrain_config` checks before any simulation. A MuJoCo
ray cast ignores a plane outside its rendered half-size, so the ground plane must extend
past the farthest goal by :data:`GROUND_CLEARANCE`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from .schema import (
    _SETTING_RULES,
    _SETTINGS,
    DEFAULT_CONFIG,
    _check_kind,
    _resolve_params,
    _resolve_settings,
    _unknown_key,
)
from .spec import TERRAIN_KINDS, Box, TerrainSpec

GROUND_CLEARANCE = 3.0
"""Plane (m) required beyond the farthest goal, so forward depth rays still hit ground."""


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
