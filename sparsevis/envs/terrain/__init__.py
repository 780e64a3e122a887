"""Terrains as data, and one arena that turns them into box geoms.

The paper trains on flat ground, a step, a ramp and stairs (Sec. II-C-3: ramp
inclinations 5.7-11.3 deg, step and riser heights 10-20 cm, stair treads 30 cm)
and tests on three unseen terrains (Sec. III): barriers of square section 10, 15
and 20 cm, ditches between 15 cm high platforms with gaps of 5-40 cm, and two
blocks of "alternating" stairs whose treads vary between 20 and 55 cm.

One concern per module (every public name is re-exported here):

* :mod:`.spec`: the terrain data (:class:`Box`, :class:`TerrainSpec`) and its
  analytic surface ``height_at``; the terrain kinds,
* ``sparsevis.schema.terrain``: one dataclass per kind (the Hydra schema of
  ``env.terrain``): its parameters with their rules, its draws and its worst case,
* :mod:`.config`: a mapping as those dataclasses, and the whole-config check that
  each kind's worst case fits the pool and the ground,
* :mod:`.generators`: one generator per kind: the boxes of the drawn course,
* :mod:`.arena`: the MuJoCo arena: its box-geom pool and the BVH refit.

Frames and units
----------------
World frame, metres and radians (ramp slopes are *configured* in degrees).
+x is forward, +y left, +z up; the ground plane is z = 0. The robot spawns at
(0, 0) facing +x and every course lies ahead of it: its first obstacle edge is at
``start_x`` (sampled per episode from the ``start_x`` range of the config). Boxes
span ``y`` in [-half_width, +half_width], wide enough that lateral drift does not
walk off the side.
"""

from .arena import TerrainArena, _quat_to_mat, _refit_body_bvh  # noqa: F401 - the two private ones for tests
from sparsevis.schema.terrain import GROUND_CLEARANCE

from .config import (
    DEFAULT_CONFIG,
    kind_config,
    max_boxes_needed,
    terrain_config,
    validate_terrain_config,
)
from .generators import generate_terrain, generate_terrain_from_config
from .spec import MAX_HEIGHT, TERRAIN_KINDS, TRAINING_TERRAINS, UNSEEN_TERRAINS, Box, TerrainSpec

# _quat_to_mat and _refit_body_bvh: private, imported by tests/envs/test_terrain.py.
__all__ = [
    "Box",
    "TerrainSpec",
    "TERRAIN_KINDS",
    "TRAINING_TERRAINS",
    "UNSEEN_TERRAINS",
    "DEFAULT_CONFIG",
    "MAX_HEIGHT",
    "GROUND_CLEARANCE",
    "generate_terrain",
    "generate_terrain_from_config",
    "validate_terrain_config",
    "terrain_config",
    "kind_config",
    "max_boxes_needed",
    "TerrainArena",
]
