"""Schema of the ``terrain`` group (``conf/terrain/paper.yaml``, mounted at ``env.terrain``):
the arena settings and one dataclass per terrain kind (as mjlab's terrain configs).

Each kind's dataclass owns its parameters (units and bounds declared beside each field with
``ruled``), how an episode draws its values from them (``sample``) and its worst case
(``worst_case``: boxes and course length, for the geom pool and the ground plane); the
geometry built from the drawn values is ``sparsevis.envs.terrain.generators``'. Rules
between fields (every kind's worst case fits the geom pool and the ground plane) are
``TerrainConfig.RELATIONS``.

A ``[low, high]`` range may also be written as one number (that value fixed): OmegaConf 2.3
types cannot say "a float or a list of two floats", so those fields are ``Any`` with a
``span`` rule. The defaults are the documented fallback of the generators
(``sparsevis.envs.terrain.DEFAULT_CONFIG``), equal to ``conf/terrain/paper.yaml`` (a test pins
them equal); the YAML stays the source of every value a composed config holds.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field
from typing import Any, List

from .rules import Relation, ruled

MAX_HEIGHT = 0.5
"""Largest single step, riser, platform or barrier height (m) the generators build.

ANYmal B's leg is ~0.4 m long; the paper's hardest riser is 0.2 m ("50% leg length").
"""


GROUND_CLEARANCE = 3.0
"""Plane (m) required beyond the farthest goal, so forward depth rays still hit ground (a
MuJoCo ray cast ignores a plane outside its rendered half-size)."""


def span(value: Any) -> tuple[float, float]:
    """A ``span`` field's ``(low, high)``: one number ``v`` is ``(v, v)``."""
    if isinstance(value, numbers.Real):
        return (float(value), float(value))
    low, high = value
    return (float(low), float(high))


def _uniform(rng, value: Any) -> float:
    return float(rng.uniform(*span(value)))


def _in_order(rng, values, shuffle: bool) -> list[float]:
    """``values`` as floats, in an order drawn from ``rng`` where ``shuffle``."""
    values = [float(v) for v in values]
    return [values[i] for i in rng.permutation(len(values))] if shuffle else values


def _height(**rule) -> Any:
    return ruled(gt=0, le=MAX_HEIGHT, unit="m", **rule)


@dataclass
class FlatTerrain:
    """No boxes; goal "end" = -inf: success = not falling."""

    def sample(self, rng) -> dict[str, Any]:
        return {}

    def worst_case(self) -> tuple[int, float]:
        """(boxes, course length in m) of the largest course this config draws."""
        return (0, 0.0)


@dataclass
class StepTerrain:
    """Climb onto a platform, walk it, step down."""

    height: Any = _height(default_factory=lambda: [0.10, 0.20], span=True)
    platform_length: float = ruled(2.0, gt=0, unit="m")

    def sample(self, rng) -> dict[str, Any]:
        return {"height": _uniform(rng, self.height)}

    def worst_case(self) -> tuple[int, float]:
        return (1, self.platform_length)


@dataclass
class RampTerrain:
    """Up-ramp, plateau, down-ramp."""

    slope_deg: Any = ruled(default_factory=lambda: [5.7, 11.3], span=True, gt=0, le=45, unit="deg")
    ramp_length: float = ruled(1.5, gt=0, unit="m")  # horizontal length of each incline
    plateau_length: float = ruled(1.0, ge=0, unit="m")

    def sample(self, rng) -> dict[str, Any]:
        return {"slope_deg": _uniform(rng, self.slope_deg)}

    def worst_case(self) -> tuple[int, float]:
        return (3 if self.plateau_length > 0 else 2, 2 * self.ramp_length + self.plateau_length)


@dataclass
class StairsTerrain:
    """``n_steps`` risers up, a landing on the n-th, ``n_steps`` risers down."""

    riser: Any = _height(default_factory=lambda: [0.10, 0.20], span=True)  # one riser height per episode
    tread: float = ruled(0.30, gt=0, unit="m")
    n_steps: int = ruled(4, ge=1, integer=True)
    landing_length: float = ruled(1.0, gt=0, unit="m")

    def sample(self, rng) -> dict[str, Any]:
        return {"riser": _uniform(rng, self.riser)}

    def worst_case(self) -> tuple[int, float]:
        return (2 * self.n_steps - 1, 2 * (self.n_steps - 1) * self.tread + self.landing_length)


@dataclass
class BarriersTerrain:
    """Square sections lying across the path (height = x-length)."""

    sizes: List[float] = _height(default_factory=lambda: [0.10, 0.15, 0.20], each=True, min_length=1)
    spacing: float = ruled(1.5, ge=0, unit="m")  # flat ground between one barrier's back face and the next's front
    shuffle: bool = ruled(False, choices=(False, True))  # true: order drawn per episode

    def sample(self, rng) -> dict[str, Any]:
        return {"sizes": _in_order(rng, self.sizes, self.shuffle)}

    def worst_case(self) -> tuple[int, float]:
        return (len(self.sizes), sum(self.sizes) + self.spacing * (len(self.sizes) - 1))


@dataclass
class DitchesTerrain:
    """Step up onto platforms separated by ditches down to z = 0."""

    height: float = _height(default=0.15)
    gaps: List[float] = ruled(
        default_factory=lambda: [0.05, 0.10, 0.15, 0.20, 0.30, 0.40], each=True, min_length=1, gt=0, unit="m"
    )
    platform_length: float = ruled(0.8, gt=0, unit="m")
    shuffle: bool = ruled(False, choices=(False, True))

    def sample(self, rng) -> dict[str, Any]:
        return {"gaps": _in_order(rng, self.gaps, self.shuffle)}

    def worst_case(self) -> tuple[int, float]:
        return (len(self.gaps) + 1, (len(self.gaps) + 1) * self.platform_length + sum(self.gaps))


@dataclass
class AlternatingStairsTerrain:
    """Two blocks, each ``n_steps`` up, a landing, ``n_steps`` down, with treads drawn per tread."""

    riser: Any = _height(default_factory=lambda: [0.10, 0.20], span=True)  # one riser height per episode
    tread: Any = ruled(default_factory=lambda: [0.20, 0.55], span=True, gt=0, unit="m")  # drawn per tread
    n_steps: int = ruled(4, ge=1, integer=True)
    landing_length: float = ruled(1.0, gt=0, unit="m")
    block_gap: float = ruled(1.0, ge=0, unit="m")  # flat ground between the blocks

    def sample(self, rng) -> dict[str, Any]:
        """The riser, then each block's 2 (n_steps - 1) treads (up, then down)."""
        riser = _uniform(rng, self.riser)
        treads = [[float(t) for t in rng.uniform(*span(self.tread), size=2 * (self.n_steps - 1))] for _ in range(2)]
        return {"riser": riser, "treads": treads}

    def worst_case(self) -> tuple[int, float]:
        block = 2 * (self.n_steps - 1) * span(self.tread)[1] + self.landing_length
        return (2 * (2 * self.n_steps - 1), 2 * block + self.block_gap)


#: The terrain kinds (``sparsevis.envs.terrain.TERRAIN_KINDS``, in this order) and their schemas.
KINDS: dict[str, type] = {
    "flat": FlatTerrain,
    "step": StepTerrain,
    "ramp": RampTerrain,
    "stairs": StairsTerrain,
    "barriers": BarriersTerrain,
    "ditches": DitchesTerrain,
    "alternating_stairs": AlternatingStairsTerrain,
}


# The rules between fields: every kind's worst case fits the geom pool and the ground plane.
def _worst_case(kind: str, block: dict) -> tuple[int, float]:
    return KINDS[kind](**block).worst_case()


def _reach(kind: str, block: dict, start_x: Any, goal_margin: float) -> float:
    """x (m) the ground plane must reach for ``kind``: its farthest goal + GROUND_CLEARANCE."""
    return span(start_x)[1] + _worst_case(kind, block)[1] + goal_margin + GROUND_CLEARANCE


def _pool_relation(kind: str) -> Relation:
    return Relation(
        (kind, "max_boxes"),
        lambda block, max_boxes: _worst_case(kind, block)[0] <= max_boxes,
        f"{{{kind}.key}}: needs up to {{n_boxes}} boxes but {{max_boxes.key}} = {{max_boxes.value}}; "
        "raise max_boxes to >= {n_boxes} or shrink the course",
        facts=lambda block, max_boxes: {"n_boxes": _worst_case(kind, block)[0]},
    )


def _ground_relation(kind: str) -> Relation:
    return Relation(
        (kind, "start_x", "goal_margin", "ground_size"),
        lambda block, start_x, margin, ground: kind == "flat" or _reach(kind, block, start_x, margin) <= ground[0],
        f"{{ground_size.key}}: x half-size {{ground_x!r}} m is too short for {{{kind}.key}}, whose farthest "
        f"goal + {GROUND_CLEARANCE} m reaches x = {{reach:.2f}} m",
        facts=lambda block, start_x, margin, ground: {
            "ground_x": ground[0],
            "reach": _reach(kind, block, start_x, margin),
        },
    )


@dataclass
class TerrainConfig:
    """``env.terrain``: the arena settings, then one block per kind of :data:`KINDS`."""

    max_boxes: int = ruled(32, ge=1, integer=True)  # geom pool of the arena
    half_width: float = ruled(2.0, gt=0, unit="m")  # lateral half-extent of every box
    friction: float = ruled(1.0, gt=0)  # sliding friction of ground and boxes
    ground_size: List[float] = ruled(default_factory=lambda: [50.0, 50.0], length=2, each=True, gt=0, unit="m")
    start_x: Any = ruled(default_factory=lambda: [1.0, 2.0], span=True, ge=0, unit="m")  # first obstacle edge
    goal_margin: float = ruled(0.5, ge=0, unit="m")  # goal x = end of course (or first block) + this
    flat: FlatTerrain = field(default_factory=FlatTerrain)
    step: StepTerrain = field(default_factory=StepTerrain)
    ramp: RampTerrain = field(default_factory=RampTerrain)
    stairs: StairsTerrain = field(default_factory=StairsTerrain)
    barriers: BarriersTerrain = field(default_factory=BarriersTerrain)
    ditches: DitchesTerrain = field(default_factory=DitchesTerrain)
    alternating_stairs: AlternatingStairsTerrain = field(default_factory=AlternatingStairsTerrain)

    # Per kind (in KINDS order) its boxes, then its ground (flat ground needs none); then the
    # plane's width.
    RELATIONS = (
        *(r for kind in KINDS for r in (_pool_relation(kind), _ground_relation(kind))),
        Relation(
            ("ground_size", "half_width"),
            lambda ground, half_width: ground[1] >= half_width,
            "{ground_size.key}: y half-size {ground_y!r} m is narrower than {half_width.key} = {half_width.value!r} m",
            facts=lambda ground, half_width: {"ground_y": ground[1]},
        ),
    )
