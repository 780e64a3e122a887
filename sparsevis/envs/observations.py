"""The observations a batch of tasks reports beside ``proprio`` (which the measurement builds):
the ray fans and the privileged terrain features, each one batch op over the tasks."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Sequence

import numpy as np

from sparsevis.envs.privileged import PRIVILEGED_DIM, privileged_features

if TYPE_CHECKING:
    from sparsevis.envs.task import LocomotionTask


def cast_rays(tasks: Sequence["LocomotionTask"]) -> np.ndarray:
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


def privileged_observation(tasks: Sequence["LocomotionTask"], states: Sequence[Mapping]) -> np.ndarray:
    """Every task's privileged terrain features (``envs/privileged.py``) on its measured state
    (``states[i]``: task i's row of a ``Measurement``), ``(n, PRIVILEGED_DIM)`` float32: the
    asymmetric critic's extra input."""
    out = np.empty((len(tasks), PRIVILEGED_DIM), np.float32)
    for i, (t, s) in enumerate(zip(tasks, states)):
        out[i] = privileged_features(
            t.terrain, s["base_pos"], float(s["yaw"]), t.foot_positions(), t.foot_radius, t.obstacle_height
        )
    return out
