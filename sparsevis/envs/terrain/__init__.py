"""Terrains as data, and one arena that turns them into box geoms.

The paper trains on flat ground, a step, a ramp and stairs (Sec. II-C-3: ramp
inclinations 5.7-11.3 deg, step and riser heights 10-20 cm, stair treads 30 cm)
and tests on three unseen terrains (Sec. III): barriers of square section 10, 15
and 20 cm, ditches between 15 cm high platforms with gaps of 5-40 cm, and two
blocks of "alternating" stairs whose treads vary between 20 and 55 cm.

One concern per module (every public name is re-exported here):

* :mod:`.spec`: the terrain data (:class:`Box`, :class:`TerrainSpec`) and its
  analytic surface ``height_at``; the terrain kinds,
* :mod:`.schema`: the parameter schema of ``env.terrain`` (defaults, one rule per
  key, resolving a kind's block),
* :mod:`.generators`: one generator per kind with its worst case (boxes, course
  length), and the whole-config check that the worst case fits the pool and the ground,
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
from .generators import (
    GROUND_CLEARANCE,
    generate_terrain,
    generate_terrain_from_config,
    max_boxes_needed,
    validate_terrain_config,
)
from .schema import DEFAULT_CONFIG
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
    "max_boxes_needed",
    "TerrainArena",
]
