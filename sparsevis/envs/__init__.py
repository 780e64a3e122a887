"""The simulation core: robot, ray fan, terrains, the composer Task and the batched env."""

from sparsevis.envs.factory import make_env, validate_env_config
from sparsevis.envs.task_spec import FixedTerrainSampler, TaskDraw

__all__ = ["make_env", "validate_env_config", "TaskDraw", "FixedTerrainSampler"]
