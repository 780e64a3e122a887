"""The stage sampler: turns a :class:`~sparsevis.curriculum.stage.Stage` into task draws.

It implements the environment's task-sampler protocol (``sparsevis.envs.task_spec.TaskSampler``):
a picklable object with ``.sample(rng: np.random.Generator) -> TaskDraw``, called at every
episode start of every sub-environment with that sub-environment's own generator.  The
sampler holds no random state of its own, so a draw depends only on the generator it is given.
"""

from __future__ import annotations

import numpy as np

from sparsevis.envs.task_spec import TaskDraw
from .stage import Stage

__all__ = ["StageSampler"]


class StageSampler:
    """Draws a terrain kind from the stage's p(T), then a command from that kind's range.

    Every call consumes exactly three uniforms from ``rng`` (terrain, vx, vy), whatever the
    terrain, so the stream of draws of a sub-environment does not shift when a stage's
    numbers change.  The reference yaw is 0 and ``yaw_lead`` is None (no turning tasks in
    training, Sec. II-C-3).
    """

    def __init__(self, stage: Stage):
        if not isinstance(stage, Stage):
            raise TypeError(f"StageSampler needs a Stage, got {type(stage).__name__}")
        self.stage = stage
        kinds = stage.terrains
        probs = np.array([stage.terrain_probs[k] for k in kinds], dtype=np.float64)
        cdf = np.cumsum(probs / probs.sum())
        cdf[-1] = 1.0  # uniforms are < 1, so the index is always valid
        self._kinds = kinds
        self._cdf = cdf
        self._ranges = tuple(stage.command_range(k) for k in kinds)

    def sample(self, rng: np.random.Generator) -> TaskDraw:
        u_terrain, u_vx, u_vy = rng.random(3)
        i = int(np.searchsorted(self._cdf, u_terrain, side="right"))
        rng_cmd = self._ranges[i]
        lo, hi = rng_cmd.vx
        vx = lo + (hi - lo) * float(u_vx)
        if abs(vx) < rng_cmd.zero_below:
            vx = 0.0
        lo, hi = rng_cmd.vy
        vy = lo + (hi - lo) * float(u_vy)
        return TaskDraw(terrain=self._kinds[i], vx=float(vx), vy=float(vy))

    def __call__(self, rng: np.random.Generator) -> TaskDraw:
        return self.sample(rng)

    def __eq__(self, other) -> bool:
        return isinstance(other, StageSampler) and other.stage == self.stage

    def __hash__(self) -> int:
        return hash(self.stage)

    def __repr__(self) -> str:
        return f"StageSampler(stage={self.stage.name!r})"
