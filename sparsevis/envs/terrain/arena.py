"""The MuJoCo arena: a ground plane and a fixed pool of box geoms, moved, never recompiled.

The geom pool
-------------
:class:`TerrainArena` compiles a ground plane and a fixed pool of ``max_boxes``
box geoms once. :meth:`TerrainArena.apply` moves and resizes pool boxes to match
a spec and parks the unused ones at x = -100 m, z = -10 m (below the plane) with
a 1 mm half-size; static world geoms never collide with each other, so parked
boxes cost nothing but a broadphase entry. A new terrain per episode therefore
never recompiles the model (recompiling costs ~40 ms per reset, ``apply`` ~1 ms).

Changing a geom after compilation leaves four derived quantities stale, and
MuJoCo trusts all of them:

* ``geom_sameframe``: the compiler marks a geom whose orientation equals its
  body's (every parked box: identity), and kinematics then copies the body's
  rotation instead of reading ``geom_quat``, so a ramp box would lie flat,
* ``geom_rbound`` (bounding-sphere radius, broadphase and ray pruning),
* ``geom_aabb`` (local-frame AABB: centre and half-sizes, shape (ngeom, 6)),
* the world body's bounding-volume hierarchy ``bvh_aabb`` (midphase: with a stale
  hierarchy a foot falls *through* a moved box, because the tree still says the
  box is where the compiler saw it).

``apply`` rewrites all four: the first three per box, the hierarchy by refitting
each node's box bottom-up over the compiled tree topology (every node again
bounds its children; the split is no longer optimal, which costs nothing with
~30 boxes). It also writes ``geom_xpos``/``geom_xmat`` in ``physics.data`` so rays
agree with the new terrain before the next ``physics.forward()``.
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np
from dm_control import composer

from sparsevis.schema import check_rules
from sparsevis.schema.terrain import TerrainConfig

from .config import DEFAULT_CONFIG, validate_terrain_config
from .spec import TerrainSpec

_PARK_POS = (-100.0, 0.0, -10.0)
_PARK_HALF = 1e-3


def _refit_body_bvh(model, body: int) -> None:
    """Recomputes ``bvh_aabb`` of ``body``'s geom hierarchy from the current geoms.

    Keeps the compiled tree topology; leaves get the AABB (in the body's inertial
    frame, as the compiler uses) of their geom's local AABB, internal nodes the
    union of their children, processed deepest level first.
    """
    num = int(model.body_bvhnum[body])
    if num == 0:
        return
    nodes = slice(int(model.body_bvhadr[body]), int(model.body_bvhadr[body]) + num)
    child, nodeid, depth = model.bvh_child[nodes], model.bvh_nodeid[nodes], model.bvh_depth[nodes]
    aabb = np.array(model.bvh_aabb[nodes])
    leaf = nodeid >= 0
    geoms = nodeid[leaf]
    # Geom pose in the body's inertial frame.
    rot_i = _quat_to_mat(model.body_iquat[body][None])[0]
    rot_g = _quat_to_mat(model.geom_quat[geoms])
    rot = np.einsum("ji,njk->nik", rot_i, rot_g)  # R_i^T R_g
    pos = (model.geom_pos[geoms] - model.body_ipos[body]) @ rot_i
    local = model.geom_aabb[geoms]
    aabb[leaf, :3] = pos + np.einsum("nij,nj->ni", rot, local[:, :3])
    aabb[leaf, 3:] = np.einsum("nij,nj->ni", np.abs(rot), local[:, 3:])
    for level in range(int(depth.max()), -1, -1):
        sel = np.flatnonzero((depth == level) & ~leaf)
        if sel.size == 0:
            continue
        left, right = aabb[child[sel, 0]], aabb[child[sel, 1]]
        low = np.minimum(left[:, :3] - left[:, 3:], right[:, :3] - right[:, 3:])
        high = np.maximum(left[:, :3] + left[:, 3:], right[:, :3] + right[:, 3:])
        aabb[sel, :3] = (low + high) / 2
        aabb[sel, 3:] = (high - low) / 2
    model.bvh_aabb[nodes] = aabb


def _quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions (w, x, y, z) -> (n, 3, 3) rotation matrices."""
    quat = np.asarray(quat, dtype=float).reshape(-1, 4)
    out = np.empty((len(quat), 9))
    for q, m in zip(quat, out):  # MuJoCo's own conversion: a C call per quaternion
        mujoco.mju_quat2Mat(m, q)
    return out.reshape(-1, 3, 3)


class TerrainArena(composer.Arena):
    """Ground plane plus a fixed pool of box geoms that :meth:`apply` reshapes.

    Geoms (world body, all static): ``"ground"`` (plane at z = 0) and
    ``"terrain_box_0"`` ... ``"terrain_box_{max_boxes-1}"``. Box ``k`` of a spec goes
    to pool box ``k``; the rest are parked below the floor. See the module
    docstring for why the pool keeps ``geom_sameframe``, ``geom_rbound``,
    ``geom_aabb`` and the world BVH in step.

    A composer Task calls :meth:`apply` from ``initialize_episode`` (after any
    recompile, which would park the pool again); with
    ``recompile_mjcf_every_episode=False`` the model is compiled once and
    ``physics.reset()`` keeps the applied terrain.

    Example::

        arena = TerrainArena.from_config(cfg.env.terrain)
        physics = mjcf.Physics.from_mjcf_model(arena.mjcf_model)
        arena.apply(physics, generate_terrain_from_config("stairs", rng, cfg.env.terrain))
    """

    def _build(
        self,
        max_boxes: int = DEFAULT_CONFIG["max_boxes"],
        ground_size=DEFAULT_CONFIG["ground_size"],
        friction: float = DEFAULT_CONFIG["friction"],
        name: str = "terrain",
    ):
        """Builds the arena.

        Args:
          max_boxes: pool size; the largest number of boxes one spec may use.
          ground_size: (x, y) half-size (m) of the ground plane; rays miss the
            plane beyond it.
          friction: sliding friction of the ground and boxes (torsional and rolling
            stay MuJoCo's defaults). A geom of higher ``priority`` (ANYmal's feet,
            priority 1) imposes its own friction instead.
          name: MJCF model name.
        """
        super()._build(name=name)
        check_rules(TerrainConfig, {"max_boxes": max_boxes})
        self._max_boxes = int(max_boxes)
        friction = [float(friction), 0.005, 0.0001]
        root = self._mjcf_root
        ground_material, box_materials = _add_look(root)
        self._ground = root.worldbody.add(
            "geom",
            name="ground",
            type="plane",
            size=[*map(float, ground_size), 0.25],
            material=ground_material,
            friction=friction,
        )
        self._boxes = tuple(
            root.worldbody.add(
                "geom",
                name=f"terrain_box_{k}",
                type="box",
                pos=_PARK_POS,
                size=[_PARK_HALF] * 3,
                material=box_materials[k % 2],
                rgba=_BOX_SHADES[k % 2],
                friction=friction,
            )
            for k in range(self._max_boxes)
        )
        self._spec: TerrainSpec | None = None

    @classmethod
    def from_config(cls, cfg: Mapping) -> "TerrainArena":
        """An arena sized by a terrain config (validated first)."""
        typed = validate_terrain_config(cfg)
        return cls(max_boxes=typed.max_boxes, ground_size=typed.ground_size, friction=typed.friction)

    @property
    def max_boxes(self) -> int:
        return self._max_boxes

    @property
    def ground_geom(self):
        """The plane's MJCF element."""
        return self._ground

    @property
    def box_geoms(self) -> tuple:
        """The pool's MJCF box elements, in spec order."""
        return self._boxes

    @property
    def ground_geoms(self) -> tuple:
        """Every terrain geom (plane and pool boxes), e.g. for "body touches ground"."""
        return (self._ground, *self._boxes)

    @property
    def spec(self) -> TerrainSpec | None:
        """The spec last applied through this arena (None before the first)."""
        return self._spec

    def apply(self, physics, spec: TerrainSpec) -> None:
        """Moves and resizes the pool boxes to build ``spec`` in ``physics``.

        Writes ``geom_pos``, ``geom_quat``, ``geom_size``, ``geom_rbound``,
        ``geom_aabb``, ``geom_sameframe`` and the world body's ``bvh_aabb`` in the model, and
        ``geom_xpos``/``geom_xmat`` in the data; never recompiles.

        Raises:
          ValueError: the spec has more boxes than the pool.
        """
        n_used = len(spec.boxes)
        if n_used > self._max_boxes:
            raise ValueError(
                f"terrain {spec.kind!r} has {n_used} boxes but the arena's pool holds max_boxes = {self._max_boxes}"
            )
        model, data = physics.model.ptr, physics.data.ptr
        ids = np.asarray(physics.bind(self._boxes).element_id)
        pos = np.tile(_PARK_POS, (self._max_boxes, 1))
        size = np.full((self._max_boxes, 3), _PARK_HALF)
        quat = np.tile((1.0, 0.0, 0.0, 0.0), (self._max_boxes, 1))
        for k, box in enumerate(spec.boxes):
            pos[k], size[k], quat[k] = box.center, box.half_size, box.quat
        model.geom_pos[ids] = pos
        model.geom_quat[ids] = quat
        model.geom_size[ids] = size
        model.geom_rbound[ids] = np.linalg.norm(size, axis=1)
        model.geom_aabb[ids] = np.hstack([np.zeros_like(size), size])
        # The compiler flags a geom whose frame matches its body's (a parked box has
        # the world's rotation) and kinematics then copies the body's pose instead of
        # reading geom_quat: clear the flag so pitched boxes stay pitched.
        model.geom_sameframe[ids] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE
        # The pool lives in the world body, whose frame is the world frame.
        data.geom_xpos[ids] = pos
        data.geom_xmat[ids] = _quat_to_mat(quat).reshape(-1, 9)
        for body in np.unique(model.geom_bodyid[ids]):
            _refit_body_bvh(model, int(body))
        self._spec = spec


# Two alternating shades so that adjacent steps stay distinguishable in videos.
_BOX_SHADES = ([0.72, 0.62, 0.50, 1.0], [0.62, 0.53, 0.43, 1.0])


def _add_look(root) -> tuple:
    """The arena's light, sky and materials (what a video shows, not what the physics
    reads): returns the ground's material and the boxes' two."""
    root.visual.headlight.set_attributes(ambient=[0.4] * 3, diffuse=[0.6] * 3, specular=[0.1] * 3)
    root.asset.add(
        "texture",
        name="skybox",
        type="skybox",
        builtin="gradient",
        rgb1=[0.4, 0.6, 0.8],
        rgb2=[0.0, 0.0, 0.0],
        width=128,
        height=128,
    )
    grid = root.asset.add(
        "texture",
        name="grid",
        type="2d",
        builtin="checker",
        width=128,
        height=128,
        rgb1=[0.2, 0.3, 0.4],
        rgb2=[0.1, 0.2, 0.3],
        mark="edge",
        markrgb=[0.8, 0.8, 0.8],
    )
    ground_material = root.asset.add(
        "material", name="grid", texture=grid, texrepeat=[2, 2], texuniform=True, reflectance=0.2
    )
    box_materials = [
        root.asset.add("material", name=f"terrain_box_{i}", rgba=rgba) for i, rgba in enumerate(_BOX_SHADES)
    ]
    root.worldbody.add(
        "light",
        name="sun",
        directional=True,
        pos=[0, 0, 10],
        dir=[0.3, 0.2, -1.0],
        diffuse=[0.6] * 3,
        specular=[0.1] * 3,
        castshadow=True,
    )
    return ground_material, box_materials
