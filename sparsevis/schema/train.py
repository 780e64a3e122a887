"""Schema of the ``train`` primary config (``conf/train.yaml``): its groups and top-level keys.

``policy`` is ``Any``: each option of ``conf/policy/`` names its own schema (training's
networks and evaluation's sources have different keys; a relation refuses the latter by
name). ``collector.workers`` is ``auto`` or an integer: no Union of str and int in
OmegaConf 2.3, so it is ``Any`` with a relation.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Mapping, Optional

from omegaconf import MISSING

from .rules import Relation, ruled

from .algo import PPOConfig
from .curriculum import CurriculumConfig
from .env import EnvConfig
from .transforms import TransformsConfig


#: ``device``: the learner's (policy, GAE, loss) and, with ``env.backend=warp``, the worlds'.
DEVICE = re.compile(r"cpu|cuda(:\d+)?")

#: ``collector.backend``: where the collection runs (``sparsevis/distributed.py``).
COLLECTOR_BACKENDS = ("local", "ray")


@dataclass
class RayCollectorConfig:
    address: Optional[str] = MISSING
    num_cpus_per_worker: float = ruled(gt=0)
    object_store_memory_mb: Optional[int] = MISSING


@dataclass
class CollectorConfig:
    workers: Any = MISSING
    threads_per_worker: int = ruled(ge=1, integer=True)
    backend: str = ruled(choices=COLLECTOR_BACKENDS)
    ray: RayCollectorConfig = MISSING

    RELATIONS = (
        Relation(
            ("workers",),
            lambda workers: workers == "auto" or _count(workers),
            "{workers} must be 'auto' or an integer >= 1",
        ),
    )


@dataclass
class LoggerConfig:
    backend: str = ruled(choices=("csv", "tensorboard", "wandb"))
    project: str = MISSING
    offline: bool = MISSING


@dataclass
class TrainConfig:
    env: EnvConfig = MISSING
    transforms: TransformsConfig = MISSING
    algo: PPOConfig = MISSING
    policy: Any = MISSING
    curriculum: CurriculumConfig = MISSING
    seed: int = ruled(ge=0, lt=2**31, integer=True)
    run_dir: str = MISSING
    resume: Optional[str] = MISSING
    overwrite: bool = MISSING
    init_from: Optional[str] = MISSING
    fork_from: Optional[str] = None  # added after runs were saved: a run's last.pt (or its directory) to fork
    distill_from: Optional[str] = None  # added after runs were saved: a teacher policy to distill (+student=distill)
    stage: Optional[str] = MISSING
    total_frames: Optional[int] = ruled(ge=0, integer=True)
    max_hours: Optional[float] = ruled(ge=0)
    checkpoint_every: int = ruled(ge=1, integer=True)
    snapshot_every: Optional[int] = ruled(ge=1, integer=True)
    progress: bool = MISSING
    device: str = "cpu"  # added after runs were saved; what this machine runs: training.checks.resolve_device
    collector: CollectorConfig = MISSING
    logger: LoggerConfig = MISSING

    RELATIONS = (
        Relation(
            ("policy",),
            lambda policy: isinstance(policy, Mapping) and "obs_keys" in policy,
            "policy={kind!r} is an evaluation policy; train one of conf/policy's networks: perceptual, blind",
            facts=lambda policy: {"kind": policy.get("kind", policy) if isinstance(policy, Mapping) else policy},
        ),
        Relation(
            ("device",),
            lambda device: isinstance(device, str) and DEVICE.fullmatch(device) is not None,
            "{device}; allowed: cpu, cuda, cuda:N",
        ),
        Relation(
            ("env.num_envs", "algo.rollout_steps", "algo.minibatches"),
            lambda n, steps, minibatches: n * steps % minibatches == 0,
            "{num_envs.key} * {rollout_steps.key} = {batch} is not divisible by {minibatches}",
            facts=lambda n, steps, minibatches: {"batch": n * steps},
        ),
        # A worker steps an equal share of the robots. "auto" picks a divisor, the Warp env
        # steps all in one process, and a count that is no integer >= 1 is CollectorConfig's
        # to refuse.
        Relation(
            ("env.num_envs", "collector.workers", "env.backend"),
            lambda n, workers, backend: backend == "warp" or not _count(workers) or n % workers == 0,
            "{num_envs} must be divisible by {workers}",
        ),
        # What the Warp env cannot do yet (envs/warp): one process steps every world on its device.
        Relation(
            ("env.backend", "collector.workers"),
            lambda backend, workers: backend != "warp" or workers in ("auto", 1),
            "{workers} with {backend.key}=warp: the Warp env steps all env.num_envs worlds in one process; "
            "allowed: 1 or auto (= 1)",
        ),
        Relation(
            ("env.backend", "collector.backend"),
            lambda env_backend, backend: env_backend != "warp" or backend == "local",
            "{backend} with {env_backend.key}=warp: the Warp env steps every world in this process on "
            "its device; allowed: local",
            names=("env_backend", "backend"),
        ),
        # privileged_obs and the hip-ground costs on warp: EnvConfig's relations (the env's own walk).
    )


def _count(x: Any) -> bool:
    """An integer >= 1 (not a bool)."""
    return isinstance(x, int) and not isinstance(x, bool) and x >= 1
