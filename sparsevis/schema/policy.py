"""Schemas of the ``policy`` group: training's networks (``perceptual``, ``blind``) and
evaluation's policy sources (``checkpoint``, ``scripted``). One schema per option: the options
have different keys, so a primary config types ``policy`` as ``Any`` and each YAML names its own
schema."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

from omegaconf import MISSING

from .rules import ruled


@dataclass
class NetworkPolicyConfig:
    name: str = MISSING
    obs_keys: List[str] = MISSING
    hidden: List[int] = MISSING
    init_std: float = MISSING
    min_std: float = MISSING
    critic_obs_keys: Optional[List[str]] = None  # null: obs_keys (saved policies predate it)


@dataclass
class CheckpointPolicyConfig:
    kind: str = MISSING


#: ``gait`` of ``policy=scripted`` (``sparsevis.evaluation.scripted``).
GAITS = ("stand", "trot")


@dataclass
class ScriptedPolicyConfig:
    kind: str = MISSING
    gait: str = ruled(choices=GAITS)
    frequency: float = MISSING
    hip_amplitude: float = MISSING
    knee_amplitude: float = MISSING
