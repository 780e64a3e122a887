"""Schemas of the ``scenario`` and ``study`` groups (``conf/scenario/``, ``conf/study/``)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Dict, List, Optional

from omegaconf import MISSING

from .rules import Relation, ruled
from .terrain import KINDS


#: ``sensor_faults``: the sections of the sensor pipeline's config that model faults
#: (``schema/transforms.py``; ``sparsevis.transforms``).
SENSOR_FAULTS = ("scale", "bias", "stuck", "spikes", "dropout", "latency")

#: ``dynamics``: the keys of ``env.randomize`` (``schema/env.py``: ``RandomizeConfig``).
DYNAMICS = ("friction_scale", "payload_kg", "motor_strength", "ray_pitch_deg", "push_interval_s", "push_velocity")


@dataclass
class ScenarioConfig:
    label: str = MISSING
    terrain: str = ruled(choices=tuple(KINDS))
    vx: float = MISSING
    vy: float = MISSING
    yaw_lead: Optional[float] = MISSING
    goal: str = ruled(choices=("end", "first_block"))
    noise_std: float = ruled(ge=0, unit="m")
    ablate: List[int] = ruled(each=True, ge=1)  # 1-based ray numbers
    repetitions: int = ruled(ge=1, integer=True)
    episode_length_s: float = ruled(gt=0, unit="s")
    terrain_params: Dict[str, Any] = MISSING
    # Sensor faults (not the paper's): transforms sections merged into the sensor pipeline,
    # e.g. {dropout: {p: 0.2}}; the values are the transforms' to check (sensor_pipeline).
    sensor_faults: Dict[str, Any] = field(default_factory=dict)
    # Physical options (not the paper's): env.randomize keys merged into the env config, e.g.
    # {friction_scale: [0.5, 0.5]}; the values are the env config's to check.
    dynamics: Dict[str, Any] = field(default_factory=dict)

    RELATIONS = (
        Relation(
            ("goal", "terrain"),
            lambda goal, terrain: goal != "first_block" or terrain == "alternating_stairs",
            "{goal} exists only on terrain alternating_stairs, not {terrain}",
        ),
        Relation(("ablate",), lambda rays: len(set(rays)) == len(rays), "{ablate} lists a ray twice"),
        Relation(
            ("sensor_faults",),
            lambda faults: not set(faults) - set(SENSOR_FAULTS),
            "{sensor_faults} names {unknown}; allowed: {allowed}",
            facts=lambda faults: {"unknown": sorted(set(faults) - set(SENSOR_FAULTS)), "allowed": list(SENSOR_FAULTS)},
        ),
        Relation(
            ("dynamics",),
            lambda dynamics: not set(dynamics) - set(DYNAMICS),
            "{dynamics} names {unknown}; allowed: {allowed}",
            facts=lambda dynamics: {"unknown": sorted(set(dynamics) - set(DYNAMICS)), "allowed": list(DYNAMICS)},
        ),
    )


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

    RELATIONS = (
        Relation(("scenarios",), bool, "{scenarios} must list at least one scenario"),
        Relation(
            ("grid",),
            lambda grid: not set(grid or ()) - set(GRID_KEYS),
            "{grid} varies {unknown}, not scenario keys; allowed: {allowed}",
            facts=lambda grid: {"unknown": sorted(set(grid or ()) - set(GRID_KEYS)), "allowed": list(GRID_KEYS)},
        ),
        Relation(
            ("reference", "layout"),
            lambda reference, layout: reference is None or layout == "table4",
            "{reference} is used by layout table4 only, not {layout}",
        ),
        Relation(
            ("layout", "reference"),
            lambda layout, reference: layout != "table4" or reference is not None,
            "{layout} needs a reference scenario ({reference.key}), the one every row is a ratio to",
        ),
    )


#: The scenario keys a study's ``grid`` may vary (every one but the row label).
GRID_KEYS = tuple(f.name for f in fields(ScenarioConfig) if f.name != "label")
