"""``build_composer_env``: one ``composer.Environment`` of the locomotion task from the env config.

The robot (``AnymalB``), the terrain arena with its geom pool, the ray fan, the robot's
terrain levels and the ``LocomotionTask`` that joins them, in the composer environment that
``batched.LocomotionEnv`` builds one of per robot and the Warp env one of for its model.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping, Sequence

import numpy as np
from dm_control import composer

from sparsevis.envs.robot import AnymalB
from sparsevis.envs.sensors import RayFan
from sparsevis.envs.task import LocomotionTask
from sparsevis.envs.task_spec import TaskSampler
from sparsevis.envs.terrain import TerrainArena
from sparsevis.envs.terrain_levels import TerrainLevels
from sparsevis.schema import EnvConfig, typed

__all__ = ["build_composer_env"]


def build_composer_env(
    cfg: EnvConfig | Mapping, task_sampler: TaskSampler, seed: int | None, initial_levels: Sequence[int] | None = None
) -> composer.Environment:
    """One composer environment of the locomotion task from the env config: an ``EnvConfig``,
    or a validated mapping (typed here; ``LocomotionEnv`` types it once for all its
    sub-environments, as a merge over the schema takes tenths of a second); ``initial_levels``: its
    terrain levels to start from (``TerrainLevels``' ``initial``)."""
    if not isinstance(cfg, EnvConfig):
        cfg = typed(EnvConfig, cfg, "env")
    r, s = cfg.robot, cfg.sensor
    robot = AnymalB(
        nominal_pose=r.nominal_pose,
        kp=r.kp,
        kd=r.kd,
        torque_limit=r.torque_limit,
        action_scale=r.action_scale,
        action_clip=r.action_clip,
        source=r.source,
        foot_condim=r.foot_condim,
    )
    arena = TerrainArena.from_config(dataclasses.asdict(cfg.terrain))
    fan = RayFan(s.n_rays, math.radians(s.fov_deg), s.max_distance)
    levels = (
        None
        if cfg.terrain_levels is None
        else TerrainLevels(cfg.terrain_levels, episode_length_s=cfg.episode_length_s, initial=initial_levels, seed=seed)
    )
    task = LocomotionTask(cfg, robot, arena, fan, task_sampler, terrain_levels=levels)
    return composer.Environment(
        # composer compares float physics time: half a step of slack ends a 1.0 s episode after
        # exactly 100 control steps (400 x 0.0025 s sums to 0.99999999999999), as the batched env does.
        task,
        time_limit=cfg.episode_length_s - 0.5 * cfg.physics_dt,
        random_state=np.random.RandomState(seed),
        recompile_mjcf_every_episode=False,  # the terrain pool is moved, never recompiled
        strip_singleton_obs_buffer_dim=True,
        raise_exception_on_physics_error=True,  # caught per sub-environment in _step
    )
