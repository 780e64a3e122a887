"""The two names the curriculum takes from the environment package.

``TaskDraw`` (``sparsevis.envs.task_spec``) is what a sampler hands the environment at every
episode start; ``TERRAIN_KINDS`` (``sparsevis.envs.terrain``) names the terrains a stage may
ask for.  Both are owned by ``sparsevis/envs``.  While ``sparsevis.envs.terrain`` does not
exist yet, a stand-in tuple with the paper's terrain kinds is used; as soon as it exists it is
used instead (only the module's absence falls back: an error inside it is raised).
"""

from __future__ import annotations

from sparsevis.envs.task_spec import TaskDraw

try:
    from sparsevis.envs.terrain import TERRAIN_KINDS
except ModuleNotFoundError as err:  # pragma: no cover - depends on the env package's progress
    if err.name != "sparsevis.envs.terrain":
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
