"""Each world's episode draws, on the host: ``LocomotionTask.initialize_episode`` without
physics.

World i owns what sub-environment i of the CPU env owns: a ``RandomState(seed + i)`` (the
composer Environment's), optional ``TerrainLevels`` (built by the env from
``env.terrain_levels`` typed once for every world) and the episode's ``TaskDraw`` and
``TerrainSpec``. ``new_episode`` makes the same draws in the same order as the Task
(``randint`` seeds the episode's generator; task, terrain, then the optional initial-state
noise), so both backends start every episode of every robot in the same state on the same
terrain; ``tests/envs_warp`` pins it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sparsevis.envs.task_spec import TaskDraw, TaskSampler
from sparsevis.envs.terrain import TerrainSpec, generate_terrain_from_config
from sparsevis.envs.terrain_levels import EpisodeEnd, TerrainLevels
from sparsevis.schema import EnvConfig


@dataclass
class Episode:
    """One world's episode as drawn: task, terrain, initial joint angles (rad) and yaw (rad),
    the goal line (m) and the terrain level (-1: none)."""

    draw: TaskDraw
    terrain: TerrainSpec
    joints: np.ndarray
    yaw: float
    goal_x: float
    level: int


class WorldEpisodes:
    """The host side of one world: its random state, levels and current episode.

    Args:
        cfg: the env's checked ``EnvConfig`` (``terrain``, ``goal``, ``init_noise``).
        sampler: the task sampler.
        seed: this world's seed (the CPU env seeds sub-environment i with ``seed + i``).
        nominal_pose: the robot's 12 nominal joint angles (rad).
        levels: this world's ``TerrainLevels`` (``env.terrain_levels``), or None.
    """

    def __init__(
        self,
        cfg: EnvConfig,
        sampler: TaskSampler,
        seed: int,
        nominal_pose: np.ndarray,
        levels: TerrainLevels | None = None,
    ):
        self.random_state = np.random.RandomState(seed)
        self.sampler = sampler
        self._terrain_cfg = cfg.terrain
        self._goal = cfg.goal
        self._joint_noise = float(cfg.init_noise.joint_pos)
        self._yaw_noise = float(cfg.init_noise.base_yaw)
        self._nominal = np.asarray(nominal_pose, dtype=np.float64)
        self.levels = levels
        self.episode: Episode | None = None
        # What the level rules read of the episode that ends: set by the env at every step.
        self.fell, self.last_x, self.last_y = False, 0.0, 0.0

    def _episode_end(self) -> EpisodeEnd:
        ep = self.episode
        margin = float(self._terrain_cfg.goal_margin)
        return EpisodeEnd(
            fell=self.fell,
            progress=self.last_x - ep.terrain.start_x,
            distance=math.hypot(self.last_x, self.last_y),
            command_speed=math.hypot(ep.draw.vx, ep.draw.vy),
            course_length=ep.terrain.goals["end"] - margin,
        )

    def new_episode(self) -> Episode:
        rng = np.random.default_rng(self.random_state.randint(2**31 - 1))
        terrain_cfg = self._terrain_cfg
        if self.levels is not None and self.episode is not None:  # the ended episode moves its level
            self.levels.update(self.episode.draw.terrain, self._episode_end())
        draw = self.sampler.sample(rng)
        level = -1
        if self.levels is not None:
            level = self.levels.draw_level(draw.terrain)
            terrain_cfg = self.levels.terrain_config(draw.terrain, terrain_cfg, level)
        terrain = generate_terrain_from_config(draw.terrain, rng, terrain_cfg)
        joints = self._nominal.copy()
        if self._joint_noise > 0:
            joints = joints + rng.uniform(-self._joint_noise, self._joint_noise, joints.shape)
        yaw = rng.uniform(-self._yaw_noise, self._yaw_noise) if self._yaw_noise > 0 else 0.0
        goal_x = terrain.goals.get(self._goal, terrain.goals["end"])
        self.episode = Episode(draw, terrain, joints, float(yaw), float(goal_x), level)
        self.fell, self.last_x, self.last_y = False, 0.0, 0.0
        return self.episode

    def levels_vector(self, n_kinds: int) -> np.ndarray:
        if self.levels is None:
            return np.full(n_kinds, -1, dtype=np.int64)
        return self.levels.levels_vector()
