"""Schemas of the ``policy`` group: training's networks (``perceptual``, ``blind``) and
evaluation's policy sources (``checkpoint``, ``scripted``). One schema per option: the options
have different keys, so a primary config types ``policy`` as ``Any`` and each YAML names its own
schema."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

from omegaconf import MISSING

from .rules import Relation, ruled


def _once(keys: List[str]) -> bool:
    return len(set(keys)) == len(keys)


#: What an actor may read beyond its current sensors (``actor_extra_keys``): the env's privileged
#: features, the sensor pipeline's earlier readings.
ACTOR_EXTRA_KEYS = ("privileged", "ray_history")


@dataclass
class NetworkPolicyConfig:
    """A network's config: what ``build_actor_critic`` takes (``sparsevis.policy.network_config``
    types a policy file's plain ``policy_cfg`` to it, under the same rules)."""

    name: str = MISSING
    obs_keys: List[str] = MISSING
    hidden: List[int] = MISSING
    init_std: float = MISSING
    min_std: float = ruled(gt=0)  # the action std's floor (0.2: the paper's minimum policy noise)
    critic_obs_keys: Optional[List[str]] = None  # null: obs_keys (saved policies predate it)
    # Inputs the actor reads beyond obs_keys (a teacher's privileged features; saved policies
    # predate it): they are the critic's own inputs too and share its normaliser.
    actor_extra_keys: List[str] = field(default_factory=list)

    RELATIONS = (
        Relation(("min_std", "init_std"), lambda low, init: low <= init, "{min_std} must be <= {init_std}"),
        Relation(("obs_keys",), _once, "{obs_keys} must name each key once"),
        # The value function reads the policy's inputs, then its own (policy.critic_extra_norm).
        Relation(
            ("obs_keys", "critic_obs_keys"),
            lambda keys, critic: not critic or (list(critic[: len(keys)]) == list(keys) and _once(critic)),
            "{critic_obs_keys} must start with {obs_keys} (the inputs the two networks share) and name each key once",
        ),
        Relation(
            ("actor_extra_keys",),
            lambda extra: set(extra) <= set(ACTOR_EXTRA_KEYS),
            "{actor_extra_keys} may name only " + ", ".join(ACTOR_EXTRA_KEYS),
        ),
        Relation(
            ("obs_keys", "critic_obs_keys", "actor_extra_keys"),
            lambda keys, critic, extra: not extra or list(critic or ()) == [*keys, *extra],
            "{actor_extra_keys} are the critic's own inputs too: {critic_obs_keys} must be {obs_keys} "
            "followed by them (+teacher=privileged sets both)",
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
