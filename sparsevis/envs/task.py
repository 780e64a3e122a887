"""The locomotion Task: the single definition of the task's semantics (Sec. II).

Per episode: a ``TaskDraw`` (terrain kind + command) from the task sampler, a terrain of
that kind generated from the terrain config and written into the arena's geom pool (no
recompilation), and the robot placed at the origin facing +x in its nominal pose.

Observations (two separate observables, so transforms can target the rays):

``proprio`` (37, float32) -- the paper's s_p, in this order:
    ====  =====================================================================
    0     d_z: base height in world coordinates (m)
    1-3   roll/pitch terms: the world z axis in the base frame (third row of R)
    4     yaw error psi_ref - psi, wrapped to [-pi, pi) (rad)
    5-6   velocity errors (v_ref - v) in the heading frame, x then y (m/s)
    7-18  joint angles q (rad), order ``robot.JOINT_NAMES``
    19-21 base linear velocity in the base frame (m/s)
    22-24 base angular velocity in the base frame (rad/s)
    25-36 joint velocities qdot (rad/s)
    ====  =====================================================================

``rays`` (n_rays, float32) -- raw distances (m), +inf for no hit (see ``sensors``).

Reward: the sum of the terms of ``rewards.REWARD_TERMS`` with the coefficients of
``env.reward``, plus ``fall_penalty`` on the step that ends in a fall.  The ``collision``
term (not in the paper; 0 unless ``c_collision`` is set) counts the bodies of
``reward.collision_bodies`` touching the terrain, their foot spheres excluded (legged_gym's
``penalize_contacts_on``).  The ``feet_air_time`` term (not in the paper; 0 unless
``c_feet_air_time`` is set) pays each foot's swing time at touchdown against a threshold
(legged_gym's); its per-foot clock is the one piece of reward state a Task carries between
steps, advanced by ``record_step`` (``measure_tasks`` only reads it).

Termination (a fall, discount 0 so that returns do not bootstrap through it): a contact
between the terrain and any robot body listed in ``termination.contact_bodies`` (base, hips,
thighs: everything but the shanks and feet), the base lower than ``min_base_height`` above
the lowest terrain under the base and its four hips, or a tilt of the base z axis beyond
``max_tilt`` rad from vertical.  (The lowest under the whole body, not the height under the
base centre: a robot whose base has just passed over the edge of a 20 cm step, hind legs
still below, stands 0.46 - 0.20 m above the step, which is no fall.)
The time limit truncates (discount 1).

Success: no fall before the time limit and, on terrains with an obstacle course, the base
has passed the course's goal line (``TerrainSpec.goals[goal]``, the end of the course plus
a margin); on flat ground, success is not falling.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Sequence

import numpy as np
from dm_control import composer
from dm_control.composer.observation import observable

from sparsevis.envs import rewards
from sparsevis.envs.privileged import PRIVILEGED_DIM, privileged_features
from sparsevis.envs.robot import AnymalB
from sparsevis.envs.sensors import RayFan
from sparsevis.envs.task_spec import TaskDraw, TaskSampler
from sparsevis.envs.terrain import (DEFAULT_CONFIG, TERRAIN_KINDS, TerrainArena, TerrainSpec,
                                    generate_terrain_from_config)
from sparsevis.envs.terrain_levels import EpisodeEnd, TerrainLevels

PROPRIO_DIM = 37
_MEASURED_IN_BATCH = object()
REWARD_TERM_NAMES = tuple(rewards.REWARD_TERMS)
#: The parameter that is an obstacle's height (m) per terrain kind, for logs by height band.
OBSTACLE_HEIGHT_PARAM = {"step": "height", "stairs": "riser", "alternating_stairs": "riser"}


def euler_from_matrix(rot: np.ndarray):
    """(roll, pitch, yaw) in rad, Z-Y-X convention, of body-to-world rotation matrices
    ``(..., 3, 3)``."""
    pitch = -np.arcsin(np.clip(rot[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(rot[..., 2, 1], rot[..., 2, 2])
    yaw = np.arctan2(rot[..., 1, 0], rot[..., 0, 0])
    return roll, pitch, yaw


def heading_frame(v_world: np.ndarray, yaw) -> np.ndarray:
    """The planar part (x, y) of world vectors ``(..., >=2)`` in the yaw-only (heading) frame."""
    c, s = np.cos(yaw), np.sin(yaw)
    vx, vy = v_world[..., 0], v_world[..., 1]
    return np.stack([c * vx + s * vy, -s * vx + c * vy], axis=-1)


class StateRow(Mapping):
    """One task's row of a batch measurement, read lazily: ``row[k]`` is ``batch[k][i]``.

    The batched env measures every robot at every step and reads few rows one by one, so a
    row is a view into the batch rather than a dict copied per robot."""

    __slots__ = ("_batch", "_i")

    def __init__(self, batch: Mapping[str, np.ndarray], i: int):
        self._batch, self._i = batch, i

    def __getitem__(self, key):
        return self._batch[key][self._i]

    def __iter__(self):
        return iter(self._batch)

    def __len__(self):
        return len(self._batch)


def step_reward(terms: np.ndarray, fallen, fall_penalty: float):
    """The reward of a control step: the sum of the Table I terms (last axis) plus
    ``fall_penalty`` on the step that ends in a fall; broadcasts over robots."""
    return terms.sum(axis=-1) + np.where(fallen, fall_penalty, 0.0)


def measure_tasks(tasks: Sequence["LocomotionTask"]) -> tuple[dict, np.ndarray]:
    """Measure the current state of every task at once, vectorised over the tasks.

    Fills each task's per-state cache: ``state`` (the quantities below, one row per task),
    the proprioceptive vector, the reward terms and the fall flag. One Task measures itself
    with a list of one; the batched env measures all its sub-environments in one call. The
    tasks must share one model layout (they are built from one config). Returns the batch
    of quantities (with ``"fallen"`` and ``"terms"``) and the proprioceptive vectors
    ``(n, 37)``.
    """
    t0 = tasks[0]
    q0, v0 = t0._qpos_adr, t0._qvel_adr
    # The per-task arrays are views into each MjData, cached at compile time (after_compile).
    qpos = np.stack([t._qpos_v for t in tasks])
    qvel = np.stack([t._qvel_v for t in tasks])
    rot = np.stack([t._base_xmat_v for t in tasks]).reshape(-1, 3, 3)
    torque = np.stack([t._force_v for t in tasks])[:, t0._act_ids]
    pos = qpos[:, q0:q0 + 3]  # the free joint's body is the base: qpos is exact
    v_world, w_body = qvel[:, v0:v0 + 3], qvel[:, v0 + 3:v0 + 6]
    roll, pitch, yaw = euler_from_matrix(rot)
    v_ref = np.array([t._v_ref for t in tasks])
    # psi_ref: fixed for the episode, or yaw_lead ahead of the measured yaw (NaN marks it).
    yaw_ref = np.array([t._yaw_ref for t in tasks])
    lead = np.isnan(yaw_ref)
    if lead.any():
        yaw_ref = np.where(lead, yaw + np.array([t._draw.yaw_lead or 0.0 for t in tasks]), yaw_ref)
    batch = {
        "base_pos": pos, "rot": rot, "roll": roll, "pitch": pitch, "yaw": yaw,
        "yaw_error": rewards.wrap_angle(yaw_ref - yaw), "v_ref": v_ref,
        "v_heading": heading_frame(v_world, yaw), "v_body": np.einsum("nji,nj->ni", rot, v_world),
        "w_body": w_body, "q": qpos[:, t0._joint_qpos], "qvel": qvel[:, t0._joint_qvel], "torque": torque,
        "collision_count": np.array([t._penalised_contact_count() for t in tasks], dtype=np.float64),
    }
    # The swing clock as it would be after this step; record_step keeps it (measuring twice is free).
    contact = np.stack([t._foot_contacts() for t in tasks])
    batch["foot_contact"] = contact
    batch["first_contact"], batch["swing"], batch["air_time_next"] = rewards.feet_air_time_step(
        np.stack([t._air_time for t in tasks]), np.stack([t._last_foot_contact for t in tasks]),
        contact, t0._control_dt)
    coeffs = t0._reward_cfg
    terms = np.stack([fn(batch, coeffs) for fn in rewards.REWARD_TERMS.values()], axis=-1)
    proprio = np.concatenate([
        pos[:, 2:3], rot[:, 2], batch["yaw_error"][:, None], v_ref - batch["v_heading"],
        batch["q"], batch["v_body"], w_body, batch["qvel"],
    ], axis=1).astype(np.float32)
    # A fall: tilt, a fatal contact, or the base too low. The height test needs the terrain
    # only for a base below the highest box top plus the minimum height.
    fallen = rot[:, 2, 2] < t0._cos_max_tilt
    fallen |= np.array([t._is_fall_contact() for t in tasks])
    low = pos[:, 2] < t0._termination["min_base_height"] + np.array([t._max_top for t in tasks])
    for i in np.flatnonzero(low & ~fallen):
        fallen[i] = tasks[i]._is_below_min_height(pos[i])
    batch["fallen"], batch["terms"] = fallen, terms
    for i, t in enumerate(tasks):
        t._state, t._terms, t._proprio_vec = StateRow(batch, i), terms[i], proprio[i]
        t._cache_key = _MEASURED_IN_BATCH  # a later _measure re-keys it on the state it finds
    return batch, proprio


def cast_rays(tasks: Sequence["LocomotionTask"]) -> np.ndarray:
    """Every task's ray fan on its current state, ``(n, n_rays)`` float32 (one batch op)."""
    t0 = tasks[0]
    origins = np.stack([t._site_xpos_v for t in tasks])
    rotations = np.stack([t._base_xmat_v for t in tasks])
    return t0._fan.cast_many([t._m for t in tasks], [t._d for t in tasks], origins,
                             rotations).astype(np.float32)


def privileged_observation(tasks: Sequence["LocomotionTask"]) -> np.ndarray:
    """Every task's privileged terrain features (``envs/privileged.py``) on its last measured
    state, ``(n, PRIVILEGED_DIM)`` float32: the asymmetric critic's extra input."""
    out = np.empty((len(tasks), PRIVILEGED_DIM), np.float32)
    for i, t in enumerate(tasks):
        s = t._state
        out[i] = privileged_features(t._terrain, s["base_pos"], float(s["yaw"]), t._d.geom_xpos[t._foot_ids],
                                     t._foot_radius, t.obstacle_height)
    return out


class LocomotionTask(composer.Task):
    """ANYmal B walking on a generated terrain, perceiving it through a ray fan.

    Args:
        robot: the ``AnymalB`` entity.
        arena: the ``TerrainArena`` with its geom pool.
        fan: the ``RayFan`` sensor.
        sensor_pos: ray origin in the base frame (m).
        terrain_cfg: the terrain config (``env.terrain``).
        reward_cfg: reward coefficients (``env.reward``).
        termination_cfg: fall thresholds (``env.termination``).
        task_sampler: draws each episode's ``TaskDraw``.
        physics_dt, control_dt: time steps (s); the paper uses 400 Hz and 100 Hz.
        spawn_height: initial base height (m).
        goal: key of ``TerrainSpec.goals`` success is measured against.
        init_noise: ``{"joint_pos", "base_yaw"}`` half-widths (rad) of the uniform noise on
            the initial joint angles and heading; 0 starts in the nominal pose facing +x.
        terrain_levels: ``env.terrain_levels`` (``sparsevis.envs.terrain_levels``), or its
            ``TerrainLevels`` state: obstacle sizes that follow this robot's own successes;
            ``None`` (the paper) draws them from ``terrain_cfg`` alone.
        privileged_obs: also observe ``privileged`` (``envs/privileged.py``), the terrain
            around the robot, for an asymmetric critic (not the paper's).
    """

    def __init__(self, robot: AnymalB, arena: TerrainArena, fan: RayFan, sensor_pos,
                 terrain_cfg: Mapping, reward_cfg: Mapping, termination_cfg: Mapping,
                 task_sampler: TaskSampler, physics_dt: float = 0.0025,
                 control_dt: float = 0.01, spawn_height: float = 0.5, goal: str = "end",
                 init_noise: Mapping | None = None,
                 terrain_levels: Mapping | TerrainLevels | None = None, privileged_obs: bool = False):
        self._robot = robot
        self._arena = arena
        self._fan = fan
        self._terrain_cfg = terrain_cfg
        self._reward_cfg = dict(reward_cfg)
        self._fall_penalty = float(self._reward_cfg.pop("fall_penalty", 0.0))
        collision_names = list(self._reward_cfg.pop("collision_bodies", ()))
        self._termination = dict(termination_cfg)
        self._sampler = task_sampler
        self._levels = (terrain_levels if terrain_levels is None or isinstance(terrain_levels, TerrainLevels)
                        else TerrainLevels(terrain_levels))
        self._spawn_height = float(spawn_height)
        self._goal = goal
        noise = dict(init_noise or {})
        self._joint_noise = float(noise.get("joint_pos", 0.0))
        self._yaw_noise = float(noise.get("base_yaw", 0.0))
        self._freejoint = arena.add_free_entity(robot).freejoint
        # The robot model's solver options (Menagerie's elliptic cones, impratio 100) belong to
        # the root model: attaching an entity does not carry its <option> over.
        option = arena.mjcf_model.option
        option.timestep = physics_dt
        option.cone = "elliptic"
        option.impratio = 100
        self.set_timesteps(control_timestep=control_dt, physics_timestep=physics_dt)
        self._site = robot.base.add("site", name="ray_origin", pos=tuple(sensor_pos), size=(0.01,),
                                    group=4)
        bodies = [robot.mjcf_model.find("body", n) for n in termination_cfg["contact_bodies"]]
        if any(b is None for b in bodies):
            raise ValueError(f"termination.contact_bodies={list(termination_cfg['contact_bodies'])} "
                             "names a body the robot does not have")
        self._fatal_bodies = bodies
        penalised = [robot.mjcf_model.find("body", n) for n in collision_names]
        if any(b is None for b in penalised):
            raise ValueError(f"reward.collision_bodies={collision_names} names a body the robot does not have")
        self._penalised_bodies = penalised
        # The foot spheres hang off the shanks: their contacts are steps, not collisions.
        self._foot_geoms = [g for g in robot.mjcf_model.find_all("geom")
                            if g.dclass is not None and g.dclass.dclass == "foot"]
        self._control_dt = float(control_dt)
        # Feet are only looked at when the swing term counts (the paper's reward never does).
        self._track_feet = self._reward_cfg.get("c_feet_air_time", 0.0) != 0.0
        self._air_time = np.zeros(len(self._foot_geoms))
        self._last_foot_contact = np.zeros(len(self._foot_geoms), dtype=bool)
        n_sub = int(round(control_dt / physics_dt))
        self._task_observables = {
            "proprio": observable.Generic(self._proprio, update_interval=n_sub),
            "rays": observable.Generic(self._rays, update_interval=n_sub),
        }
        if privileged_obs:
            self._task_observables["privileged"] = observable.Generic(self._privileged, update_interval=n_sub)
        for obs in self._task_observables.values():
            obs.enabled = True
        # Placeholders until the first episode: composer evaluates observables at build time.
        self._draw = TaskDraw("flat", 0.0, 0.0)
        self._terrain = generate_terrain_from_config("flat", np.random.default_rng(0), terrain_cfg)
        self._goal_x = self._terrain.goals["end"]
        self._yaw0 = 0.0
        self._max_top = 0.0
        self._set_command_arrays()
        self._fallen = False
        self._reached_goal = False
        self._last_x = 0.0
        self._last_y = 0.0
        self._level = -1
        self.last_reward_terms = np.zeros(len(REWARD_TERM_NAMES))
        self._cache_key = None
        self._episode = 0
        self._state: dict = {}
        self._cos_max_tilt = math.cos(self._termination["max_tilt"])

    # -- composer API ---------------------------------------------------------------------
    @property
    def root_entity(self):
        return self._arena

    @property
    def task_observables(self):
        return self._task_observables

    def after_compile(self, physics, random_state):
        # Raw MuJoCo structs and index arrays: the per-step code reads them directly, as
        # dm_control's named-indexing wrappers cost more than the maths here.
        self._m, self._d = physics.model.ptr, physics.data.ptr
        model = self._m
        self._base_id = int(physics.bind(self._robot.base).element_id)
        # The base and its four hips: where the height-above-terrain test looks down.
        hips = [self._robot.mjcf_model.find("body", n) for n in ("LF_HIP", "RF_HIP", "LH_HIP", "RH_HIP")]
        self._height_bodies = np.array([self._base_id, *(int(physics.bind(h).element_id) for h in hips)])
        self._site_id = int(physics.bind(self._site).element_id)
        self._site_local = np.asarray(self._site.pos, dtype=np.float64)
        self._is_terrain = np.zeros(model.ngeom, dtype=bool)
        self._is_terrain[physics.bind(self._arena.ground_geoms).element_id] = True
        fatal_body = np.zeros(model.nbody, dtype=bool)
        fatal_body[physics.bind(self._fatal_bodies).element_id] = True
        self._is_fatal = fatal_body[model.geom_bodyid]
        # geom pair -> a fall: one side terrain, the other a body that must not touch it
        self._fatal_pair = np.outer(self._is_terrain, self._is_fatal) | np.outer(self._is_fatal, self._is_terrain)
        penalised_body = np.zeros(model.nbody, dtype=bool)
        if self._penalised_bodies:
            penalised_body[physics.bind(self._penalised_bodies).element_id] = True
        self._is_penalised = penalised_body[model.geom_bodyid]
        # geom -> its foot's slot in the swing clock (-1: not a foot)
        self._foot_slot = np.full(model.ngeom, -1)
        self._foot_ids = np.zeros(0, dtype=int)  # geom ids in slot order
        if self._foot_geoms:
            self._foot_ids = np.asarray(physics.bind(self._foot_geoms).element_id, dtype=int)
            self._is_penalised[self._foot_ids] = False
            self._foot_slot[self._foot_ids] = np.arange(len(self._foot_ids))
        self._foot_radius = float(model.geom_size[self._foot_ids[0], 0]) if len(self._foot_ids) else 0.0
        self._geom_body = np.asarray(model.geom_bodyid)
        self._any_penalised = bool(self._is_penalised.any())
        fj = physics.bind(self._freejoint)
        self._qpos_adr = int(fj.qposadr)
        self._qvel_adr = int(fj.dofadr)
        joints = physics.bind(self._robot.joints)
        self._joint_qpos = np.asarray(joints.qposadr, dtype=int)
        self._joint_qvel = np.asarray(joints.dofadr, dtype=int)
        self._act_ids = np.asarray(physics.bind(self._robot.actuators).element_id, dtype=int)
        fingerprint = np.random.default_rng(12345)  # fixed weights: any state change moves the dot product
        self._fp_qpos = fingerprint.uniform(1.0, 2.0, model.nq)
        self._fp_qvel = fingerprint.uniform(1.0, 2.0, model.nv)
        # Views into this physics' data (valid until the next compile), read every step.
        data = self._d
        self._qpos_v, self._qvel_v, self._force_v = data.qpos, data.qvel, data.actuator_force
        self._base_xmat_v = data.xmat[self._base_id]
        self._site_xpos_v = data.site_xpos[self._site_id]
        self._ctrl_v = data.ctrl

    def set_task_sampler(self, sampler: TaskSampler) -> None:
        """Sampler for the next episodes (the curriculum's hook into the task)."""
        self._sampler = sampler

    def initialize_episode(self, physics, random_state):
        rng = np.random.default_rng(random_state.randint(2**31 - 1))
        terrain_cfg = self._terrain_cfg
        if self._levels is not None and self._episode > 0:  # the episode that just ended moves its level
            self._levels.update(self._draw.terrain, self._episode_end())
        self._draw = self._sampler.sample(rng)
        if self._levels is not None:
            terrain_cfg = self._levels.terrain_config(self._draw.terrain, terrain_cfg)
            self._level = self._levels.level(self._draw.terrain)
        self._terrain = generate_terrain_from_config(self._draw.terrain, rng, terrain_cfg)
        self._goal_x = self._terrain.goals.get(self._goal, self._terrain.goals["end"])
        self._arena.apply(physics, self._terrain)
        # The highest point of the terrain: only a base below it plus the minimum height needs
        # the height query. A box pitched by p tops out at cz + |sin p| hx + cos p hz.
        self._max_top = max((b.center[2] + abs(math.sin(b.pitch)) * b.half_size[0] + math.cos(b.pitch) * b.half_size[2]
                             for b in self._terrain.boxes), default=0.0)
        # Drawn after the task and terrain, and only when asked for: without noise an
        # episode's draws (and so every seeded result) are what they were before it existed.
        joints = np.asarray(self._robot.nominal_pose, dtype=float)
        if self._joint_noise > 0:
            joints = joints + rng.uniform(-self._joint_noise, self._joint_noise, joints.shape)
        yaw = rng.uniform(-self._yaw_noise, self._yaw_noise) if self._yaw_noise > 0 else 0.0
        data = self._d
        q0 = self._qpos_adr
        data.qpos[q0:q0 + 3] = (0.0, 0.0, self._spawn_height)
        data.qpos[q0 + 3:q0 + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        data.qpos[self._joint_qpos] = joints
        data.qvel[:] = 0.0
        data.ctrl[self._act_ids] = self._robot.nominal_pose
        self._yaw0 = yaw
        self._set_command_arrays()
        self._fallen = False
        self._reached_goal = False
        self._last_x = 0.0
        self._last_y = 0.0
        self._air_time[:] = 0.0
        self._last_foot_contact[:] = False
        self._cache_key = None
        self._episode += 1
        self.last_reward_terms = np.zeros(len(REWARD_TERM_NAMES))

    def _set_command_arrays(self) -> None:
        # The episode's command as measure_tasks reads it: v_ref, and psi_ref (NaN: yaw_lead).
        d = self._draw
        self._v_ref = np.array((d.vx, d.vy))
        self._yaw_ref = self._yaw0 + d.yaw_ref if d.yaw_lead is None else math.nan

    def before_step(self, physics, action, random_state):
        self.set_joint_targets(self._robot.joint_targets(action))

    def set_joint_targets(self, q_des: np.ndarray) -> None:
        """The PD targets (rad) of ``before_step``, for a caller that mapped actions to targets
        for many robots at once with ``AnymalB.joint_targets`` (a pure, vectorised map)."""
        self._ctrl_v[self._act_ids] = q_des

    def after_step(self, physics, random_state):
        s = self._measure(physics)
        self.record_step(bool(s["fallen"]), float(s["base_pos"][0]), float(s["base_pos"][1]))

    def record_step(self, fallen: bool, x: float, y: float) -> None:
        """What ``after_step`` keeps of a measured step (a fall, the base's x and y, the goal
        line, the feet's swing clock), for a caller that measured many tasks at once with
        ``measure_tasks``."""
        self._air_time = np.array(self._state["air_time_next"])
        self._last_foot_contact = np.array(self._state["foot_contact"])
        self._fallen = fallen
        self._last_x = x
        self._last_y = y
        if x >= self._goal_x:
            self._reached_goal = True

    def get_reward(self, physics):
        s = self._measure(physics)
        self.last_reward_terms = self._terms
        return float(step_reward(self._terms, s["fallen"], self._fall_penalty))

    def should_terminate_episode(self, physics):
        return self._fallen

    def get_discount(self, physics):
        return 0.0 if self._fallen else 1.0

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
        return self._draw

    @property
    def terrain(self) -> TerrainSpec:
        return self._terrain

    @property
    def state(self) -> dict:
        """The quantities of the last measured control step (see ``_measure``)."""
        return self._state

    @property
    def terrain_level(self) -> int:
        """The terrain level this episode was drawn at; -1 without terrain levels or on a
        terrain kind that has none (flat ground)."""
        return self._level

    @property
    def terrain_levels(self) -> np.ndarray:
        """This robot's level per terrain kind (``TERRAIN_KINDS`` order; -1: none), as the
        next episode of each kind will draw it."""
        if self._levels is None:
            return np.full(len(TERRAIN_KINDS), -1, dtype=np.int64)
        return self._levels.levels_vector()

    @property
    def obstacle_height(self) -> float:
        """This episode's riser or step height (m; ``OBSTACLE_HEIGHT_PARAM``); NaN on other
        terrains."""
        name = OBSTACLE_HEIGHT_PARAM.get(self._terrain.kind)
        return float(self._terrain.params.get(name, math.nan)) if name else math.nan

    def _episode_end(self) -> EpisodeEnd:
        """The episode that has just ended, as the terrain-level rules read it."""
        margin = float(self._terrain_cfg.get("goal_margin", DEFAULT_CONFIG["goal_margin"]))
        return EpisodeEnd(fell=self._fallen, progress=self._last_x - self._terrain.start_x,
                          distance=math.hypot(self._last_x, self._last_y),  # the spawn is at (0, 0)
                          command_speed=math.hypot(self._draw.vx, self._draw.vy),
                          course_length=self._terrain.goals["end"] - margin)

    @property
    def goal_x(self) -> float:
        """x (m, world) the base must pass for success; -inf on flat ground."""
        return self._goal_x

    @property
    def fallen(self) -> bool:
        return self._fallen

    @property
    def success(self) -> bool:
        """True while the robot has not fallen and has passed the goal line."""
        return self._reached_goal and not self._fallen

    def reward_terms(self, physics) -> dict[str, float]:
        self._measure(physics)
        return dict(zip(REWARD_TERM_NAMES, map(float, self._terms)))

    def _cache_key_now(self) -> tuple:
        # Valid for one physical state: same time, episode and a fingerprint of (qpos, qvel),
        # so a state written from outside at the same time is not read stale.
        d = self._d
        return (d.time, self._episode, float(d.qpos @ self._fp_qpos + d.qvel @ self._fp_qvel))

    def _measure(self, physics) -> dict:
        """Every quantity of a control step, computed once per physics state."""
        key = self._cache_key_now()
        # A batch measurement carries no key (its caller used it at once): re-measure once here.
        if self._cache_key is _MEASURED_IN_BATCH or key != self._cache_key:
            measure_tasks([self])
            self._cache_key = key
        return self._state

    def fall_causes(self) -> tuple[str, ...]:
        """Which fall tests the current state fails, for diagnosis (empty when none does):
        ``"tilt"``, ``"height"``, and ``"contact:<body>"`` for each robot body (robot-model
        name, e.g. ``LH_HIP``) touching the terrain.  Reads the physics state as it is now, so
        call it on the step that ended in a fall, before the env resets that sub-env."""
        self._measure(None)
        causes = []
        if self._state["rot"][2, 2] < self._cos_max_tilt:
            causes.append("tilt")
        if self._is_below_min_height(self._state["base_pos"]):
            causes.append("height")
        d, bodies = self._d, set()
        for geom in (d.contact.geom[: d.ncon] if d.ncon else ()):
            if self._fatal_pair[geom[0], geom[1]]:
                g = geom[0] if self._is_fatal[geom[0]] else geom[1]
                bodies.add(self._m.body(int(self._m.geom_bodyid[g])).name.split("/")[-1])
        causes.extend(f"contact:{b}" for b in sorted(bodies))
        return tuple(causes)

    def _is_fall_contact(self) -> bool:
        d = self._d
        if not d.ncon:
            return False
        geom = d.contact.geom
        return bool(self._fatal_pair[geom[:, 0], geom[:, 1]].any())

    def _penalised_contact_count(self) -> int:
        """Bodies of ``reward.collision_bodies`` touching the terrain now (feet excluded)."""
        d = self._d
        if not (self._any_penalised and d.ncon):
            return 0
        return rewards.penalised_contact_count(d.contact.geom[: d.ncon], self._is_terrain,
                                               self._is_penalised, self._geom_body)

    def _foot_contacts(self) -> np.ndarray:
        """Which feet (slots of ``_foot_slot``) touch the terrain now; all False when the swing
        term is off."""
        touching = np.zeros(len(self._foot_geoms), dtype=bool)
        d = self._d
        if not (self._track_feet and d.ncon):
            return touching
        geom = d.contact.geom[: d.ncon]
        g0, g1 = geom[:, 0], geom[:, 1]
        feet = np.concatenate([g1[self._is_terrain[g0]], g0[self._is_terrain[g1]]])
        slots = self._foot_slot[feet]
        touching[slots[slots >= 0]] = True
        return touching

    def _is_below_min_height(self, pos) -> bool:
        min_height = self._termination["min_base_height"]
        z = pos[2]
        if z >= min_height + self._max_top:  # above every box: no terrain query needed
            return False
        xy = self._d.xpos[self._height_bodies, :2]
        return bool(z - float(self._terrain.height_at(xy[:, 0], xy[:, 1]).min()) < min_height)

    def observe(self, physics) -> tuple[np.ndarray, np.ndarray]:
        """(proprio, rays) of the current state, as the observables report them."""
        return self._proprio(physics), self._rays(physics)

    def _proprio(self, physics) -> np.ndarray:
        self._measure(physics)
        return self._proprio_vec

    def _rays(self, physics) -> np.ndarray:
        return cast_rays([self])[0]

    def _privileged(self, physics) -> np.ndarray:
        self._measure(physics)
        return privileged_observation([self])[0]
