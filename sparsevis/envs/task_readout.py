"""What a ``LocomotionTask`` reports: the inputs a measurement reads and the episode's quantities.

``TaskReadout`` is the read-only half of ``task.LocomotionTask`` (a base class of it): the raw
MuJoCo views, index layout and contact masks that ``measurement.measure_tasks`` and
``observations.cast_rays`` read of each task, and what callers read of the episode (its draw,
terrain, levels, fall and success, the causes of a fall). It holds no state of its own: every
attribute it reads is set by ``LocomotionTask`` (``__init__``, ``after_compile``,
``initialize_episode``, ``record_step``).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sparsevis.envs.measurement import MeasureLayout, Reading, StateRow
from sparsevis.envs.robot import AnymalB
from sparsevis.envs.sensors import RayFan
from sparsevis.envs.task_spec import TaskDraw
from sparsevis.envs.terrain import TerrainSpec

__all__ = ["OBSTACLE_HEIGHT_PARAM", "TaskReadout"]

#: The parameter that is an obstacle's height (m) per terrain kind, for logs by height band.
OBSTACLE_HEIGHT_PARAM = {"step": "height", "stairs": "riser", "alternating_stairs": "riser"}
#: What a reading holds for a per-hip or per-foot quantity whose cost is not charged (read-only use).
_UNCHARGED = np.zeros(4)


class TaskReadout:
    """The read-only views of a ``LocomotionTask`` (see the module docstring)."""

    # -- what the measurement and the observations read --------------------------------------
    @property
    def layout(self) -> MeasureLayout:
        return self._layout

    def reading(self) -> Reading:
        """This task's raw inputs to a measurement of its current state (``measure_tasks``)."""
        ep, c, d = self._ep, self._contacts, self._d
        return Reading(
            self._qpos_v,
            self._qvel_v,
            self._base_xmat_v,
            self._force_v,
            ep.v_ref,
            ep.yaw_ref,
            ep.draw.yaw_lead or 0.0,
            c.collision_count(d),
            c.foot_contacts(d),
            self._air_time,
            self._last_foot_contact,
            c.fall_contact(d),
            ep.max_top,
            *self._ground_under_hips(),
            c.foot_stumbles(d),
            *self._feet_over_ground(),
        )

    def _feet_over_ground(self) -> tuple[np.ndarray, np.ndarray]:
        """(each foot sphere's lowest point above the terrain under its centre in m, each foot's
        horizontal speed in m/s), as they are in the physics now, in swing-clock slot order:
        made only where ``feet_clearance`` is charged (zeros otherwise, as its term is then 0)."""
        if not self._layout.coeffs["c_feet_clearance"]:
            return _UNCHARGED, _UNCHARGED
        feet = self.foot_positions()
        clearance = feet[:, 2] - self._foot_radius - self._ep.terrain.height_at(feet[:, 0], feet[:, 1])
        speed = np.empty(len(feet))
        for slot, geom in enumerate(self._contacts.foot_ids):
            mujoco.mj_objectVelocity(self._m, self._d, mujoco.mjtObj.mjOBJ_GEOM, int(geom), self._velocity, 0)
            speed[slot] = math.hypot(self._velocity[3], self._velocity[4])  # [angular; linear], world axes
        return clearance, speed

    def _ground_under_hips(self) -> tuple[float, np.ndarray]:
        """(mean terrain height under the four hips, each hip's height above the terrain under
        it), in m, as they are in the physics now: one terrain query, made only where a cost
        reads it (0 and zeros otherwise, as each cost's term is then 0)."""
        c = self._layout.coeffs
        if not (c["c_base_height"] or c["c_hip_height"]):
            return 0.0, _UNCHARGED
        hips = self._d.xpos[self._height_bodies[1:]]
        ground = self._ep.terrain.height_at(hips[:, 0], hips[:, 1])
        return float(ground.mean()), (hips[:, 2] - ground if c["c_hip_height"] else _UNCHARGED)

    def is_below_min_height(self, pos) -> bool:
        """Whether the base at ``pos`` is lower than ``min_base_height`` above the lowest terrain
        under the base and its four hips (as they are in the physics now)."""
        min_height = self._layout.min_base_height
        z = pos[2]
        if z >= min_height + self._ep.max_top:  # above every box: no terrain query needed
            return False
        xy = self._d.xpos[self._height_bodies, :2]
        return bool(z - float(self._ep.terrain.height_at(xy[:, 0], xy[:, 1]).min()) < min_height)

    @property
    def mj_model(self):  # the raw MjModel and MjData, valid until the next compile
        return self._m

    @property
    def mj_data(self):
        return self._d

    @property
    def fan(self) -> RayFan:
        return self._fan

    def ray_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The ray origin (world, m) and the fan's rotation (9,) now: views into the data (the
        base's rotation), or the base's rotation times the mount's where ``env.randomize``
        pitched it this episode."""
        if self._mount is None:
            return self._site_xpos_v, self._base_xmat_v
        return self._site_xpos_v, (self._base_xmat_v.reshape(3, 3) @ self._mount).reshape(9)

    def foot_positions(self) -> np.ndarray:
        """The foot spheres' centres (world, m), swing-clock slot order."""
        return self._d.geom_xpos[self._contacts.foot_ids]

    @property
    def foot_radius(self) -> float:
        return self._foot_radius

    # -- quantities -------------------------------------------------------------------------
    @property
    def robot(self) -> AnymalB:
        return self._robot

    @property
    def fall_penalty(self) -> float:
        """Reward added on the step that ends in a fall (``env.reward.fall_penalty``)."""
        return self._fall_penalty

    @property
    def draw(self) -> TaskDraw:
        return self._ep.draw

    @property
    def terrain(self) -> TerrainSpec:
        return self._ep.terrain

    @property
    def state(self) -> StateRow | dict:
        """The quantities (``measurement.py``) of the last measurement kept: the last control
        step's (``record_step``) or, after ``observe``, the state it observed; ``{}`` after a
        reset until one of them."""
        return self._state

    @property
    def terrain_level(self) -> int:
        """The terrain level this episode was drawn at; -1 without terrain levels or on a
        terrain kind that has none (flat ground)."""
        return self._ep.level

    @property
    def terrain_levels(self) -> np.ndarray:
        """This robot's level per terrain kind (``TERRAIN_KINDS`` order; -1: none), as the
        next episode of each kind will draw it."""
        return self._episodes.levels_vector()

    @property
    def obstacle_height(self) -> float:
        """This episode's riser or step height (m; ``OBSTACLE_HEIGHT_PARAM``); NaN on other
        terrains."""
        terrain = self._ep.terrain
        name = OBSTACLE_HEIGHT_PARAM.get(terrain.kind)
        return float(terrain.params.get(name, math.nan)) if name else math.nan

    @property
    def goal_x(self) -> float:
        """x (m, world) the base must pass for success; -inf on flat ground."""
        return self._ep.goal_x

    @property
    def fallen(self) -> bool:
        return self._fallen

    @property
    def success(self) -> bool:
        """True while the robot has not fallen and has passed the goal line."""
        return self._reached_goal and not self._fallen

    def fall_causes(self) -> tuple[str, ...]:
        """Which fall tests the current state fails, for diagnosis (empty when none does):
        ``"tilt"``, ``"height"``, and ``"contact:<body>"`` for each robot body (robot-model
        name, e.g. ``LH_HIP``) touching the terrain.  Reads the physics state as it is now, so
        call it on the step that ended in a fall, before the env resets that sub-env."""
        causes = []
        if self._base_xmat_v[8] < self._cos_max_tilt:  # rot[2, 2]
            causes.append("tilt")
        q0 = self._qpos_adr
        if self.is_below_min_height(self._qpos_v[q0 : q0 + 3]):
            causes.append("height")
        causes.extend(f"contact:{b}" for b in self._contacts.fatal_bodies_touching(self._m, self._d))
        return tuple(causes)
