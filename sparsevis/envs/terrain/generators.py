"""One generator per terrain kind: the boxes of a course, from its kind's config and the
values drawn for the episode.

A kind's dataclass (``sparsevis.schema.terrain``) holds its parameters, draws the episode's
values (``sample``) and knows its worst case; a generator here turns the drawn values into
boxes and checkpoints. :func:`generate_terrain` draws ``start_x`` first, then the kind's
values, so equal seeds give equal specs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

from sparsevis.schema.terrain import (
    AlternatingStairsTerrain,
    BarriersTerrain,
    DitchesTerrain,
    RampTerrain,
    StairsTerrain,
    StepTerrain,
    TerrainConfig,
    span,
)

from .config import DEFAULT_CONFIG, _ruled, block_of, kind_config, kind_schema, settings
from .spec import Box, TerrainSpec


@dataclasses.dataclass
class _Course:
    params: dict[str, float]
    boxes: list[Box]
    checkpoints: dict[str, float]  # x before the goal margin; must hold "end"


def _column(x0: float, x1: float, top: float, half_width: float) -> Box:
    """A box standing on the floor from x0 to x1 with its top at ``top``."""
    return Box(((x0 + x1) / 2, 0.0, top / 2), ((x1 - x0) / 2, half_width, top / 2))


def _flat(p, v, x0, hw) -> _Course:
    return _Course({}, [], {"end": -math.inf})


def _step(p: StepTerrain, v, x0, hw) -> _Course:
    x1 = x0 + p.platform_length
    return _Course({"height": v["height"]}, [_column(x0, x1, v["height"], hw)], {"end": x1})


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


def _ramp(p: RampTerrain, v, x0, hw) -> _Course:
    length, plateau = p.ramp_length, p.plateau_length
    height = length * math.tan(math.radians(v["slope_deg"]))
    x_top, x_down = x0 + length, x0 + length + plateau
    boxes = [_ramp_box(x0, length, height, True, hw)]
    if plateau > 0:
        boxes.append(_column(x_top, x_down, height, hw))
    boxes.append(_ramp_box(x_down, length, height, False, hw))
    return _Course({"slope_deg": v["slope_deg"], "height": height}, boxes, {"end": x_down + length})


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


def _stairs(p: StairsTerrain, v, x0, hw) -> _Course:
    treads = [float(p.tread)] * (p.n_steps - 1)
    boxes, x_end = _stair_block(x0, v["riser"], treads, p.landing_length, treads, hw)
    return _Course({"riser": v["riser"]}, boxes, {"end": x_end})


def _barriers(p: BarriersTerrain, v, x0, hw) -> _Course:
    boxes, x = [], x0
    for size in v["sizes"]:
        boxes.append(_column(x, x + size, size, hw))  # square section: height = x-length
        x += size + p.spacing
    return _Course({}, boxes, {"end": x - p.spacing})


def _ditches(p: DitchesTerrain, v, x0, hw) -> _Course:
    length, height = p.platform_length, float(p.height)
    boxes, x = [_column(x0, x0 + length, height, hw)], x0 + length
    for gap in v["gaps"]:
        x += gap  # the ditch goes down to the floor, z = 0
        boxes.append(_column(x, x + length, height, hw))
        x += length
    return _Course({}, boxes, {"end": x})


def _alternating_stairs(p: AlternatingStairsTerrain, v, x0, hw) -> _Course:
    riser, n = v["riser"], p.n_steps
    boxes, x, checkpoints = [], x0, {}
    for block, treads in zip(("first_block", "end"), v["treads"]):
        block_boxes, x = _stair_block(x, riser, treads[: n - 1], p.landing_length, treads[n - 1 :], hw)
        boxes += block_boxes
        checkpoints[block] = x
        x += p.block_gap
    treads_all = [t for treads in v["treads"] for t in treads]
    params = {"riser": riser}
    if treads_all:
        params.update(tread_min=min(treads_all), tread_max=max(treads_all))
    return _Course(params, boxes, checkpoints)


_DEFAULT_PLACEMENT = {key: DEFAULT_CONFIG[key] for key in ("start_x", "half_width", "goal_margin")}

#: The generator of each kind: (the kind's config, the values it drew, x0, half width) -> course.
_GENERATORS: dict[str, Callable[..., _Course]] = {
    "flat": _flat,
    "step": _step,
    "ramp": _ramp,
    "stairs": _stairs,
    "barriers": _barriers,
    "ditches": _ditches,
    "alternating_stairs": _alternating_stairs,
}


def generate_terrain(
    kind: str,
    rng,
    params: Mapping | Any | None = None,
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
        values (its dataclass's ``sample``), so equal seeds give equal specs.
      params: the kind's dataclass (``sparsevis.schema.terrain``), or its block of the
        terrain config as a mapping (missing keys take the defaults of
        ``conf/terrain/paper.yaml``). Ranges are ``[low, high]`` and sampled uniformly;
        one number fixes the value.
      start_x: ``[low, high]`` (m) of the first obstacle edge, or one number.
      half_width: lateral half-extent (m) of every box.
      goal_margin: metres added past the end of a course (and of the first block
        of alternating stairs) for the goal x coordinates.

    Raises:
      ValueError: unknown kind (the message lists the allowed ones) or bad params.
    """
    p = kind_config(kind, params)
    _ruled(TerrainConfig, {"start_x": start_x, "half_width": half_width, "goal_margin": goal_margin}, "")
    return _generate(kind, p, rng, start_x, half_width, goal_margin)


def _generate(kind: str, p: Any, rng, start_x, half_width, goal_margin) -> TerrainSpec:
    x0 = float(rng.uniform(*span(start_x)))
    course = _GENERATORS[kind](p, p.sample(rng), x0, float(half_width))
    goals = {name: float(x) + goal_margin for name, x in course.checkpoints.items()}
    return TerrainSpec(
        kind=kind,
        params={k: float(v) for k, v in course.params.items()},
        boxes=tuple(course.boxes),
        goals=goals,
        start_x=x0,
    )


def generate_terrain_from_config(kind: str, rng, cfg: Mapping | TerrainConfig) -> TerrainSpec:
    """:func:`generate_terrain` with everything taken from a whole terrain config.

    ``cfg`` is the ``env.terrain`` block (``conf/terrain/paper.yaml``) as a mapping (turned
    into the kind's dataclass and the settings once) or a ``TerrainConfig``; missing keys
    fall back to :data:`DEFAULT_CONFIG`.
    """
    kind_schema(kind)
    given = {**_DEFAULT_PLACEMENT, **settings(cfg)}
    p = block_of(cfg, kind)
    return _generate(kind, p, rng, given["start_x"], given["half_width"], given["goal_margin"])
