"""The observations a batch of tasks reports beside ``proprio`` (which the measurement builds):
the ray fans and the privileged terrain features, each one batch op over the tasks."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, Sequence

import numpy as np

from sparsevis.envs.privileged import PRIVILEGED_DIM, privileged_features
from sparsevis.envs.sensors import RayFan
from sparsevis.envs.terrain import TerrainSpec


class ObservedTask(Protocol):
    """What the observations read of a task (``task.LocomotionTask`` offers it)."""

    fan: RayFan
    mj_model: Any
    mj_data: Any
    terrain: TerrainSpec
    foot_radius: float
    obstacle_height: float

    def ray_pose(self) -> tuple[np.ndarray, np.ndarray]: ...

    def foot_positions(self) -> np.ndarray: ...


def cast_rays(tasks: Sequence[ObservedTask]) -> np.ndarray:
    """Every task's ray fan on its current state, ``(n, n_rays)`` float32."""
    poses = [t.ray_pose() for t in tasks]
    return (
        tasks[0]
        .fan.cast_many(
            [t.mj_model for t in tasks],
            [t.mj_data for t in tasks],
            np.stack([p[0] for p in poses]),
            np.stack([p[1] for p in poses]),
        )
        .astype(np.float32)
    )


def privileged_observation(tasks: Sequence[ObservedTask], states: Sequence[Mapping]) -> np.ndarray:
    """Every task's privileged terrain features (``envs/privileged.py``) on its measured state
    (``states[i]``: task i's row of a ``Measurement``), ``(n, PRIVILEGED_DIM)`` float32: the
    asymmetric critic's extra input."""
    out = np.empty((len(tasks), PRIVILEGED_DIM), np.float32)
    for i, (t, s) in enumerate(zip(tasks, states)):
        out[i] = privileged_features(
            t.terrain, s["base_pos"], float(s["yaw"]), t.foot_positions(), t.foot_radius, t.obstacle_height
        )
    return out
