"""Schemas of the ``scenario`` and ``study`` groups (``conf/scenario/``, ``conf/study/``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from omegaconf import MISSING

from .rules import ruled


@dataclass
class ScenarioConfig:
    label: str = MISSING
    terrain: str = MISSING
    vx: float = MISSING
    vy: float = MISSING
    yaw_lead: Optional[float] = MISSING
    goal: str = ruled(choices=("end", "first_block"))
    noise_std: float = ruled(ge=0, unit="m")
    ablate: List[int] = ruled(each=True, ge=1)  # 1-based ray numbers
    repetitions: int = ruled(ge=1, integer=True)
    episode_length_s: float = ruled(gt=0, unit="s")
    terrain_params: Dict[str, Any] = MISSING


#: ``figures[].kind``: what a study's figure plots (``evaluation/plots.py``).
FIGURE_KINDS = ("velocities", "joints")


@dataclass
class FigureConfig:
    kind: str = ruled(choices=FIGURE_KINDS)
    name: str = MISSING
    scenarios: List[str] = MISSING


#: ``layout``: the table a study fills (``evaluation/tables.py``).
LAYOUTS = ("table3", "table4", "table5", "ablation", "turning")


@dataclass
class StudyConfig:
    title: str = MISSING
    layout: str = ruled(choices=LAYOUTS)
    scenarios: List[str] = MISSING
    reference: Optional[str] = None
    grid: Optional[Dict[str, List[Any]]] = None
    include_base: bool = True
    figures: List[FigureConfig] = field(default_factory=list)
