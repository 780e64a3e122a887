"""Training curriculum of the paper (Sec. II-C-3): stages as data, a task sampler per stage,
and the rule that ends a stage (policy noise reaching its 0.2 floor, or a frame budget).

The numbers live in ``conf/curriculum/stage/*.yaml`` and ``conf/curriculum/*.yaml``.
"""

from sparsevis.envs.task_spec import TaskDraw
from sparsevis.envs.terrain import TERRAIN_KINDS
from .config import curriculum_from_config, stage_from_config
from .sampler import StageSampler
from .schedule import NOISE_TOL, Curriculum, StageRecord
from .stage import CommandRange, Stage

__all__ = [
    "CommandRange",
    "Curriculum",
    "NOISE_TOL",
    "Stage",
    "StageRecord",
    "TERRAIN_KINDS",
    "TaskDraw",
    "StageSampler",
    "curriculum_from_config",
    "stage_from_config",
]
