"""One robot's episodes as drawn: the task, the terrain and the initial pose (Sec. II).

``EpisodeDraws.draw`` makes an episode's draws in a fixed order from the generator the Task
seeds per episode: the ended episode first moves its terrain level (with terrain levels on),
then the ``TaskDraw`` from the task sampler, the terrain of that kind from the terrain config
(narrowed to the robot's level), and last, only when asked for, the noise on the initial
joint angles and heading -- so that without noise every seeded result is what it was before
the noise existed. The Task writes the episode into the physics (``initialize_episode``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from sparsevis.envs.task_spec import TaskDraw, TaskSampler
from sparsevis.envs.terrain import TERRAIN_KINDS, TerrainSpec, generate_terrain_from_config, terrain_config
from sparsevis.envs.terrain_levels import EpisodeEnd, TerrainLevels
from sparsevis.schema.terrain import TerrainConfig


def terrain_top(spec: TerrainSpec) -> float:
    """The highest point of the terrain (m; 0 on flat ground): only a base below it plus the
    minimum height needs the height query. A box pitched by p tops out at
    cz + |sin p| hx + cos p hz."""
    return max(
        (
            b.center[2] + abs(math.sin(b.pitch)) * b.half_size[0] + math.cos(b.pitch) * b.half_size[2]
            for b in spec.boxes
        ),
        default=0.0,
    )


@dataclass(frozen=True, eq=False)
class Episode:
    """One episode as drawn, with the command as the measurement reads it."""

    draw: TaskDraw
    terrain: TerrainSpec
    joints: np.ndarray  # initial joint angles (rad), robot.JOINT_NAMES order
    yaw: float  # initial heading (rad)
    goal_x: float  # x (m, world) the base must pass for success; -inf on flat ground
    level: int  # the terrain level drawn at; -1: none
    max_top: float  # terrain_top(terrain)
    v_ref: np.ndarray  # (vx, vy) m/s, heading frame
    yaw_ref: float  # psi_ref (rad, world); NaN: yaw_lead ahead of the measured yaw

    @classmethod
    def of(cls, draw: TaskDraw, terrain: TerrainSpec, joints, yaw: float, goal: str, level: int) -> "Episode":
        return cls(
            draw,
            terrain,
            joints,
            yaw,
            terrain.goals.get(goal, terrain.goals["end"]),
            level,
            terrain_top(terrain),
            np.array((draw.vx, draw.vy)),
            yaw + draw.yaw_ref if draw.yaw_lead is None else math.nan,
        )


class EpisodeDraws:
    """Draws one robot's episodes.

    Args:
        sampler: draws each episode's ``TaskDraw``.
        terrain_cfg: the terrain config (``env.terrain``): a ``TerrainConfig``, or a mapping
            typed here (``terrain.terrain_config``).
        goal: key of ``TerrainSpec.goals`` success is measured against.
        nominal_pose: the robot's 12 nominal joint angles (rad).
        joint_noise, yaw_noise: half-widths (rad) of the uniform noise on the initial joint
            angles and heading; 0 draws nothing.
        levels: this robot's ``TerrainLevels``, or ``None`` (the paper).
    """

    def __init__(
        self,
        sampler: TaskSampler,
        terrain_cfg: Mapping | TerrainConfig,
        goal: str,
        nominal_pose,
        joint_noise: float = 0.0,
        yaw_noise: float = 0.0,
        levels: TerrainLevels | None = None,
    ):
        self.sampler = sampler
        self.levels = levels
        self._terrain_cfg = terrain_config(terrain_cfg)
        self._goal = goal
        self._nominal = np.asarray(nominal_pose, dtype=float)
        self._joint_noise = float(joint_noise)
        self._yaw_noise = float(yaw_noise)

    def levels_vector(self) -> np.ndarray:
        """The robot's level per terrain kind (``TERRAIN_KINDS`` order; -1: none), as the next
        episode of each kind will draw it."""
        if self.levels is None:
            return np.full(len(TERRAIN_KINDS), -1, dtype=np.int64)
        return self.levels.levels_vector()

    def placeholder(self) -> Episode:
        """Flat ground and no command, until the first draw (composer evaluates observables
        when it builds the environment)."""
        terrain = generate_terrain_from_config("flat", np.random.default_rng(0), self._terrain_cfg)
        return Episode.of(TaskDraw("flat", 0.0, 0.0), terrain, self._nominal, 0.0, self._goal, -1)

    def end_of(self, episode: Episode, fell: bool, x: float, y: float) -> EpisodeEnd:
        """An episode that has just ended with the base at (x, y), as the terrain-level rules
        read it."""
        margin = float(self._terrain_cfg.goal_margin)
        return EpisodeEnd(
            fell=fell,
            progress=x - episode.terrain.start_x,
            distance=math.hypot(x, y),  # the spawn is at (0, 0)
            command_speed=math.hypot(episode.draw.vx, episode.draw.vy),
            course_length=episode.terrain.goals["end"] - margin,
        )

    def draw(self, rng: np.random.Generator, ended: tuple[Episode, EpisodeEnd] | None = None) -> Episode:
        """The next episode; ``ended``: the last episode and how it ended (``end_of``), which
        moves its terrain level; ``None`` before the first."""
        terrain_cfg, level = self._terrain_cfg, -1
        if self.levels is not None and ended is not None:
            self.levels.update(ended[0].draw.terrain, ended[1])
        draw = self.sampler.sample(rng)
        if self.levels is not None:
            level = self.levels.draw_level(draw.terrain)
            terrain_cfg = self.levels.terrain_config(draw.terrain, terrain_cfg, level)
        terrain = generate_terrain_from_config(draw.terrain, rng, terrain_cfg)
        joints = self._nominal
        if self._joint_noise > 0:
            joints = joints + rng.uniform(-self._joint_noise, self._joint_noise, joints.shape)
        yaw = rng.uniform(-self._yaw_noise, self._yaw_noise) if self._yaw_noise > 0 else 0.0
        return Episode.of(draw, terrain, joints, yaw, self._goal, level)
