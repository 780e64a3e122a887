"""Which contacts of a compiled model the task counts, and the queries on a state's contacts.

Every contact the task looks at is between a terrain geom (the ground and the box pool) and
a robot geom: with a body of ``termination.contact_bodies`` it is a fall; with a body of
``reward.collision_bodies`` a collision, unless the geom is a foot sphere (the feet hang off
the shanks, and their contacts are steps); a foot sphere touching the terrain is a footfall
for the swing clock.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sparsevis.envs import rewards


@dataclass(frozen=True, eq=False)
class ContactMasks:
    """Per-geom masks of one compiled model (``build``) and the contact queries on them.

    ``track_feet``: footfalls are looked at only when the swing term counts (the paper's
    reward never does); otherwise ``foot_contacts`` reports none. ``track_stumble``: the
    feet's stumbles likewise, for the stumble term only."""

    is_terrain: np.ndarray  # (ngeom,) the ground and the box pool
    is_fatal: np.ndarray  # (ngeom,) a geom of a body whose terrain contact is a fall
    fatal_pair: np.ndarray  # (ngeom, ngeom) one side terrain, the other fatal
    is_penalised: np.ndarray  # (ngeom,) a geom of a collision body, foot spheres excluded
    geom_body: np.ndarray  # (ngeom,) each geom's body id
    foot_ids: np.ndarray  # the foot spheres' geom ids, in swing-clock slot order
    foot_slot: np.ndarray  # (ngeom,) a geom's slot in the swing clock; -1: not a foot
    track_feet: bool
    any_penalised: bool
    track_stumble: bool = False

    @classmethod
    def build(
        cls, model, terrain_geoms, fatal_bodies, penalised_bodies, foot_geoms, track_feet: bool, track_stumble=False
    ) -> "ContactMasks":
        """The masks of ``model`` (an ``MjModel``) from element ids: the terrain geoms, the
        bodies whose contacts are falls or collisions, and the foot spheres."""
        is_terrain = np.zeros(model.ngeom, dtype=bool)
        is_terrain[terrain_geoms] = True
        fatal_body = np.zeros(model.nbody, dtype=bool)
        fatal_body[fatal_bodies] = True
        is_fatal = fatal_body[model.geom_bodyid]
        penalised_body = np.zeros(model.nbody, dtype=bool)
        if len(penalised_bodies):
            penalised_body[penalised_bodies] = True
        is_penalised = penalised_body[model.geom_bodyid]
        foot_ids = np.asarray(foot_geoms, dtype=int)
        is_penalised[foot_ids] = False
        foot_slot = np.full(model.ngeom, -1)
        foot_slot[foot_ids] = np.arange(len(foot_ids))
        fatal_pair = np.outer(is_terrain, is_fatal) | np.outer(is_fatal, is_terrain)
        return cls(
            is_terrain,
            is_fatal,
            fatal_pair,
            is_penalised,
            np.asarray(model.geom_bodyid),
            foot_ids,
            foot_slot,
            bool(track_feet),
            bool(is_penalised.any()),
            bool(track_stumble),
        )

    def fall_contact(self, data) -> bool:
        """Whether a fatal body touches the terrain in ``data`` (an ``MjData``)."""
        if not data.ncon:
            return False
        geom = data.contact.geom
        return bool(self.fatal_pair[geom[:, 0], geom[:, 1]].any())

    def collision_count(self, data) -> int:
        """Bodies of ``reward.collision_bodies`` touching the terrain (feet excluded)."""
        if not (data.ncon and self.any_penalised):
            return 0
        return rewards.penalised_contact_count(
            data.contact.geom[: data.ncon], self.is_terrain, self.is_penalised, self.geom_body
        )

    def foot_contacts(self, data) -> np.ndarray:
        """Which feet (swing-clock slots) touch the terrain; all False unless ``track_feet``."""
        touching = np.zeros(len(self.foot_ids), dtype=bool)
        if not (self.track_feet and data.ncon):
            return touching
        geom = data.contact.geom[: data.ncon]
        g0, g1 = geom[:, 0], geom[:, 1]
        feet = np.concatenate([g1[self.is_terrain[g0]], g0[self.is_terrain[g1]]])
        slots = self.foot_slot[feet]
        touching[slots[slots >= 0]] = True
        return touching

    def foot_stumbles(self, data) -> bool:
        """Whether a foot sphere touches the terrain through a contact whose normal is mostly
        horizontal (``rewards.is_stumble``: a toe against a riser face); False unless
        ``track_stumble``."""
        if not (self.track_stumble and data.ncon):
            return False
        geom = data.contact.geom[: data.ncon]
        foot = (self.is_terrain[geom[:, 0]] & (self.foot_slot[geom[:, 1]] >= 0)) | (
            self.is_terrain[geom[:, 1]] & (self.foot_slot[geom[:, 0]] >= 0)
        )
        return bool(foot.any() and rewards.is_stumble(data.contact.frame[: data.ncon][foot, :3]).any())

    def fatal_bodies_touching(self, model, data) -> list[str]:
        """The robot-model names (e.g. ``LH_HIP``) of the fatal bodies touching the terrain,
        sorted."""
        bodies = set()
        for geom in data.contact.geom[: data.ncon] if data.ncon else ():
            if self.fatal_pair[geom[0], geom[1]]:
                g = geom[0] if self.is_fatal[geom[0]] else geom[1]
                bodies.add(model.body(int(model.geom_bodyid[g])).name.split("/")[-1])
        return sorted(bodies)
