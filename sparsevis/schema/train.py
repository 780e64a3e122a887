"""Schema of the ``train`` primary config (``conf/train.yaml``): its groups and top-level keys.

``policy`` is ``Any``: each option of ``conf/policy/`` names its own schema (training's
networks and evaluation's sources have different keys; ``check_config`` refuses the latter
by name). ``collector.workers`` is ``auto`` or an integer: no Union of str and int in
OmegaConf 2.3, so it is ``Any`` and ``train.resolve_workers`` checks it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from omegaconf import MISSING

from .rules import ruled

from .algo import PPOConfig
from .curriculum import CurriculumConfig
from .env import EnvConfig
from .transforms import TransformsConfig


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
    stage: Optional[str] = MISSING
    total_frames: Optional[int] = ruled(ge=0, integer=True)
    max_hours: Optional[float] = ruled(ge=0)
    checkpoint_every: int = ruled(ge=1, integer=True)
    snapshot_every: Optional[int] = ruled(ge=1, integer=True)
    progress: bool = MISSING
    device: str = "cpu"  # added after runs were saved: cpu | cuda | cuda:N (training.checks.resolve_device)
    collector: CollectorConfig = MISSING
    logger: LoggerConfig = MISSING
