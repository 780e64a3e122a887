"""The two names the curriculum takes from the environment package.

``TaskDraw`` (``sparsevis.envs.task_spec``) is what a sampler hands the environment at every
episode start; ``TERRAIN_KINDS`` (``sparsevis.envs.terrain``) names the terrains a stage may
ask for.  Both are owned by ``sparsevis/envs``.  While those modules are not written yet this
file provides stand-ins that are *identical* to the agreed interface; as soon as the real
modules exist they are used instead (only a missing module falls back: an error inside an
existing module is raised, never hidden).
"""

from __future__ import annotations

from dataclasses import dataclass


def _missing(err: ModuleNotFoundError, module: str) -> bool:
    """True when ``err`` says that ``module`` itself (not one of its imports) is absent."""
    return err.name is not None and (err.name == module or module.startswith(err.name + "."))


try:
    from sparsevis.envs.task_spec import TaskDraw
except ModuleNotFoundError as err:  # pragma: no cover - depends on the env package's progress
    if not _missing(err, "sparsevis.envs.task_spec"):
        raise

    @dataclass(frozen=True)
    class TaskDraw:  # type: ignore[no-redef]
        """Stand-in for ``sparsevis.envs.task_spec.TaskDraw`` (identical fields)."""

        terrain: str  # one of TERRAIN_KINDS
        vx: float  # forward reference velocity, body/heading frame, m/s
        vy: float  # lateral reference velocity (+ = left), m/s
        yaw_ref: float = 0.0  # reference yaw relative to the initial yaw, rad
        yaw_lead: float | None = None  # yaw_ref kept this far ahead of the measured yaw


try:
    from sparsevis.envs.terrain import TERRAIN_KINDS
except ModuleNotFoundError as err:  # pragma: no cover - depends on the env package's progress
    if not _missing(err, "sparsevis.envs.terrain"):
        raise
    #: Terrain kinds of the paper: the four seen in training (Sec. II-C-3) and the three
    #: unseen ones of Sec. III (barriers, ditches, alternating stairs).
    TERRAIN_KINDS = (
        "flat",
        "step",
        "ramp",
        "stairs",
        "barriers",
        "ditches",
        "alternating_stairs",
    )

TERRAIN_KINDS = tuple(TERRAIN_KINDS)

__all__ = ["TaskDraw", "TERRAIN_KINDS"]
