"""Schemas of the ``curriculum`` group and its ``curriculum/stage`` options."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Optional

from omegaconf import MISSING

from .rules import Relation, ruled


@dataclass
class CommandConfig:
    vx: Any = MISSING  # m/s, [low, high] or one number
    vy: Any = MISSING
    zero_below: float = ruled(0.0, ge=0)  # m/s; |vx| below it is 0


@dataclass
class StageConfig:
    name: Optional[str] = None  # null: the stage's key under curriculum.stages
    end_on_noise: bool = True
    max_frames: Optional[int] = None
    terrain_probs: Dict[str, float] = MISSING
    # terrain -> CommandConfig, checked by curriculum/config.py: typed Dict[str, CommandConfig],
    # OmegaConf 2.3 refuses to add a key to it from a mapping ("Invalid type assigned: dict is
    # not a subclass of CommandConfig"), i.e. +curriculum.stages.delta.commands.barriers={...}
    commands: Dict[str, Any] = MISSING


@dataclass
class CurriculumConfig:
    stages: Dict[str, StageConfig] = MISSING
    order: List[str] = MISSING
    min_policy_noise: float = ruled(gt=0)
    noise_tol: float = ruled(1.0e-5, ge=0)
    start: Optional[str] = None
    stop_after: Optional[str] = None

    RELATIONS = (
        Relation(("order",), bool, "{order} must be a non-empty list of stage names"),
        Relation(
            ("order", "stages"),
            lambda order, stages: all(name in stages for name in order),
            "{order} names stage(s) {missing} that are not in {stages.key} {names}",
            facts=lambda order, stages: {"missing": [n for n in order if n not in stages], "names": list(stages)},
        ),
    )
