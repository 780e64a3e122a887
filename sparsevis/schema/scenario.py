"""Schemas of the ``scenario`` and ``study`` groups (``conf/scenario/``, ``conf/study/``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from omegaconf import MISSING


@dataclass
class ScenarioConfig:
    label: str = MISSING
    terrain: str = MISSING
    vx: float = MISSING
    vy: float = MISSING
    yaw_lead: Optional[float] = MISSING
    goal: str = MISSING
    noise_std: float = MISSING
    ablate: List[int] = MISSING
    repetitions: int = MISSING
    episode_length_s: float = MISSING
    terrain_params: Dict[str, Any] = MISSING


@dataclass
class FigureConfig:
    kind: str = MISSING
    name: str = MISSING
    scenarios: List[str] = MISSING


@dataclass
class StudyConfig:
    title: str = MISSING
    layout: str = MISSING
    scenarios: List[str] = MISSING
    reference: Optional[str] = None
    grid: Optional[Dict[str, List[Any]]] = None
    include_base: bool = True
    figures: List[FigureConfig] = field(default_factory=list)
