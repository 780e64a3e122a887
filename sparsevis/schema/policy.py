"""Schemas of the ``policy`` group: training's networks (``perceptual``, ``blind``) and
evaluation's policy sources (``checkpoint``, ``scripted``). One schema per option: the options
have different keys, so a primary config types ``policy`` as ``Any`` and each YAML names its own
schema."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

from omegaconf import MISSING

from .rules import Relation, ruled


def _once(keys: List[str]) -> bool:
    return len(set(keys)) == len(keys)


@dataclass
class NetworkPolicyConfig:
    """``build_actor_critic`` holds a policy file's config to these rules too (``check_rules``:
    the keys it has), and the observation keys to the env's observations."""

    name: str = MISSING
    obs_keys: List[str] = MISSING
    hidden: List[int] = MISSING
    init_std: float = MISSING
    min_std: float = ruled(gt=0)  # the action std's floor (0.2: the paper's minimum policy noise)
    critic_obs_keys: Optional[List[str]] = None  # null: obs_keys (saved policies predate it)

    RELATIONS = (
        Relation(("min_std", "init_std"), lambda low, init: low <= init, "{min_std} must be <= {init_std}"),
        Relation(("obs_keys",), _once, "{obs_keys} must name each key once"),
        # The value function reads the policy's inputs, then its own (policy.critic_extra_norm).
        Relation(
            ("obs_keys", "critic_obs_keys"),
            lambda keys, critic: not critic or (list(critic[: len(keys)]) == list(keys) and _once(critic)),
            "{critic_obs_keys} must start with {obs_keys} (the inputs the two networks share) and name each key once",
        ),
    )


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
