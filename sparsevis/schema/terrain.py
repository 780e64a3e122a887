"""Schema of the ``terrain`` group (``conf/terrain/paper.yaml``, mounted at ``env.terrain``):
the arena settings and one dataclass per terrain kind (as mjlab's terrain configs).

A ``[low, high]`` range may also be written as one number (that value fixed): OmegaConf 2.3
types cannot say "a float or a list of two floats", so those fields are ``Any`` and
``sparsevis.envs.terrain.schema`` parses them (one range parser, with the allowed interval
of each parameter).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List

from omegaconf import MISSING


@dataclass
class FlatTerrain:
    pass


@dataclass
class StepTerrain:
    height: Any = MISSING  # m, [low, high] or one number
    platform_length: float = MISSING


@dataclass
class RampTerrain:
    slope_deg: Any = MISSING  # deg, [low, high] or one number
    ramp_length: float = MISSING
    plateau_length: float = MISSING


@dataclass
class StairsTerrain:
    riser: Any = MISSING  # m, [low, high] or one number
    tread: float = MISSING
    n_steps: int = MISSING
    landing_length: float = MISSING


@dataclass
class BarriersTerrain:
    sizes: List[float] = MISSING
    spacing: float = MISSING
    shuffle: bool = MISSING


@dataclass
class DitchesTerrain:
    height: float = MISSING
    gaps: List[float] = MISSING
    platform_length: float = MISSING
    shuffle: bool = MISSING


@dataclass
class AlternatingStairsTerrain:
    riser: Any = MISSING  # m, [low, high] or one number
    tread: Any = MISSING  # m, [low, high] or one number (drawn per tread)
    n_steps: int = MISSING
    landing_length: float = MISSING
    block_gap: float = MISSING


@dataclass
class TerrainConfig:
    max_boxes: int = MISSING
    half_width: float = MISSING
    friction: float = MISSING
    ground_size: List[float] = MISSING
    start_x: Any = MISSING  # m, [low, high] or one number
    goal_margin: float = MISSING
    flat: FlatTerrain = MISSING
    step: StepTerrain = MISSING
    ramp: RampTerrain = MISSING
    stairs: StairsTerrain = MISSING
    barriers: BarriersTerrain = MISSING
    ditches: DitchesTerrain = MISSING
    alternating_stairs: AlternatingStairsTerrain = MISSING
