"""Schemas of the ``curriculum`` group and its ``curriculum/stage`` options, and of a
curriculum's saved progress.

``StageConfig``'s rules and relations serve a stage node (composition, ``stage_from_config``)
and the public ``Stage(...)`` alike (``curriculum/stage.py`` hands its arguments to the walker
as they are), so their predicates read values of any type; ``CurriculumConfig``'s serve
``Curriculum(...)`` too (its stages' names as ``order``).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Dict, List, Optional

from omegaconf import MISSING

from .rules import Relation, ruled
from .terrain import KINDS

#: Tolerance on sum(p(T)) == 1.
PROB_SUM_TOL = 1e-6
#: The version ``Curriculum.state_dict`` writes, the one ``load_state_dict`` reads.
STATE_VERSION = 1

COMMAND_KEYS = ("vx", "vy", "zero_below")
_ALLOWED_KINDS = ", ".join(KINDS)


def _is_probability(p: Any) -> bool:
    return isinstance(p, numbers.Real) and not isinstance(p, bool) and math.isfinite(p) and p >= 0


def _first(pairs: Mapping, bad) -> dict:
    """The first ``kind`` (and its ``entry``) of ``pairs`` that ``bad`` holds of, for a message."""
    kind = next(k for k, v in pairs.items() if bad(v))
    return {"kind": kind, "entry": pairs[kind]}


def _unknown_kinds(keys: Mapping) -> dict:
    return {"unknown": [k for k in keys if k not in KINDS], "allowed": _ALLOWED_KINDS}


def _unknown_command_keys(commands: Mapping) -> dict:
    found = _first(commands, lambda c: not set(c) <= set(COMMAND_KEYS))
    return {**found, "unknown": sorted(set(found["entry"]) - set(COMMAND_KEYS))}


@dataclass
class CommandConfig:
    vx: Any = MISSING  # m/s, [low, high] or one number
    vy: Any = MISSING
    zero_below: float = ruled(0.0, ge=0)  # m/s; |vx| below it is 0


@dataclass
class StageConfig:
    name: Optional[str] = None  # null: the stage's key under curriculum.stages
    end_on_noise: bool = True
    max_frames: Optional[int] = ruled(None, integral=True, ge=1)  # 1e9 too: Stage(max_frames=1e9)
    terrain_probs: Dict[str, float] = MISSING
    # terrain -> CommandConfig, checked by curriculum/config.py: typed Dict[str, CommandConfig],
    # OmegaConf 2.3 refuses to add a key to it from a mapping ("Invalid type assigned: dict is
    # not a subclass of CommandConfig"), i.e. +curriculum.stages.delta.commands.barriers={...}
    commands: Dict[str, Any] = MISSING

    # In this order: each relation reads values the ones before it let through (types first).
    RELATIONS = (
        Relation(
            ("terrain_probs",),
            lambda probs: isinstance(probs, Mapping) and len(probs) > 0,
            "{terrain_probs} must be a non-empty mapping terrain -> probability",
        ),
        Relation(
            ("terrain_probs",),
            lambda probs: all(k in KINDS for k in probs),
            "{terrain_probs} has unknown terrain(s) {unknown}; allowed: {allowed}",
            facts=_unknown_kinds,
        ),
        Relation(
            ("terrain_probs",),
            lambda probs: all(map(_is_probability, probs.values())),
            "{terrain_probs.key}.{kind}={entry!r} must be a finite number >= 0 (a probability)",
            facts=lambda probs: _first(probs, lambda p: not _is_probability(p)),
        ),
        Relation(
            ("terrain_probs",),
            lambda probs: abs(math.fsum(probs.values()) - 1.0) <= PROB_SUM_TOL,
            "{terrain_probs} must sum to 1, got sum {total!r}; when overriding one probability adjust another one too",
            facts=lambda probs: {"total": math.fsum(probs.values())},
        ),
        Relation(
            ("commands",),
            lambda commands: isinstance(commands, Mapping),
            "{commands} must be a mapping terrain -> command range",
        ),
        Relation(
            ("commands",),
            lambda commands: all(k in KINDS for k in commands),
            "{commands} has unknown terrain(s) {unknown}; allowed: {allowed}",
            facts=_unknown_kinds,
        ),
        Relation(
            ("commands",),
            lambda commands: all(isinstance(c, Mapping) for c in commands.values()),
            "{commands.key}.{kind}={entry!r} must be a CommandRange or a mapping with keys vx, vy, zero_below",
            facts=lambda commands: _first(commands, lambda c: not isinstance(c, Mapping)),
        ),
        Relation(
            ("commands",),
            lambda commands: all(set(c) <= set(COMMAND_KEYS) for c in commands.values()),
            "{commands.key}.{kind}={entry!r} has unknown key(s) {unknown}; allowed: vx, vy, zero_below",
            facts=_unknown_command_keys,
        ),
        Relation(
            ("terrain_probs", "commands"),
            lambda probs, commands: all(k in commands for k, p in probs.items() if p > 0),
            "{commands.key} has no command range for terrain(s) {missing} that have a positive "
            "probability in {terrain_probs}; it has {have}",
            facts=lambda probs, commands: {
                "missing": [k for k, p in probs.items() if p > 0 and k not in commands],
                "have": sorted(commands),
            },
        ),
        Relation(("end_on_noise",), lambda end: isinstance(end, bool), "{end_on_noise} must be a bool"),
        Relation(
            ("end_on_noise", "max_frames"),
            lambda end, max_frames: end or max_frames is not None,
            "{end_on_noise} needs max_frames (a frame budget), got {max_frames}: otherwise the stage never ends",
        ),
    )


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
            ("order",),
            lambda order: len(set(order)) == len(order),
            "{order} must name each stage once, got {twice} more than once",
            facts=lambda order: {"twice": sorted({n for n in order if order.count(n) > 1})},
        ),
        Relation(
            ("order", "stages"),
            lambda order, stages: all(name in stages for name in order),
            "{order} names stage(s) {missing} that are not in {stages.key} {names}",
            facts=lambda order, stages: {"missing": [n for n in order if n not in stages], "names": list(stages)},
        ),
    )


@dataclass
class StageRecordConfig:
    """A record of a saved curriculum's ``history`` (``curriculum.schedule.StageRecord``); its
    ``frames`` rule is also ``Curriculum.observe``'s."""

    stage: Any = MISSING
    frames: Any = ruled(integral=True, ge=0)
    total_frames: Any = ruled(integral=True, ge=0)
    noise: Optional[Any] = ruled(ge=0)  # None: no noise observed in the stage
    reason: Any = ruled(choices=("noise", "max_frames", "manual"))


@dataclass
class CurriculumStateConfig:
    """``Curriculum.state_dict()``: its keys and its values as saved (``Any``: none converted;
    a count may be an integral float). That its stage names are the curriculum's own needs the
    curriculum (``Curriculum.load_state_dict``)."""

    version: Any = ruled(choices=(STATE_VERSION,))
    stage_names: List[Any] = MISSING
    stage: Any = MISSING
    index: Any = ruled(integral=True, ge=0)
    stop_after: Any = MISSING
    frames_in_stage: Any = ruled(integral=True, ge=0)
    total_frames: Any = ruled(integral=True, ge=0)
    last_noise: Any = MISSING
    stage_ended: Any = MISSING
    finished: Any = MISSING
    history: List[StageRecordConfig] = MISSING

    RELATIONS = (
        Relation(
            ("index", "stage", "stage_names"),
            lambda index, stage, names: index < len(names) and names[int(index)] == stage,
            "{index} and {stage} do not agree: {stage_names}",
        ),
    )
