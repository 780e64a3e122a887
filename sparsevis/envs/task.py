"""The locomotion Task: the single definition of the task's semantics (Sec. II): per episode a
terrain and a command, the observations ``proprio`` (37) and ``rays``, the reward of
``rewards.REWARD_TERMS``, falls and success. The observation layout, reward terms, fall test
and success rule: docs/env.md, *The locomotion task*."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from dm_control import composer
from dm_control.composer.observation import observable

from sparsevis.envs import rewards
from sparsevis.envs.contacts import ContactMasks
from sparsevis.envs.episode import Episode, EpisodeDraws
from sparsevis.envs.measurement import MeasureLayout, StateRow, measure_tasks
from sparsevis.envs.observations import cast_rays, privileged_observation
from sparsevis.envs.randomize import ModelRandomizer, draw_dynamics, draw_push, mount_rotation, push_steps
from sparsevis.envs.robot import AnymalB
from sparsevis.envs.sensors import RayFan
from sparsevis.envs.task_readout import OBSTACLE_HEIGHT_PARAM, TaskReadout
from sparsevis.envs.task_spec import TaskSampler
from sparsevis.envs.terrain import TerrainArena
from sparsevis.envs.terrain_levels import TerrainLevels
from sparsevis.schema import EnvConfig, check_rules
from sparsevis.schema.env import randomizes

PROPRIO_DIM = 37
REWARD_TERM_NAMES = tuple(rewards.REWARD_TERMS)

__all__ = ["PROPRIO_DIM", "REWARD_TERM_NAMES", "OBSTACLE_HEIGHT_PARAM", "LocomotionTask"]


class LocomotionTask(TaskReadout, composer.Task):
    """ANYmal B walking on a generated terrain, perceiving it through a ray fan.

    Args:
        cfg: the env config as an ``EnvConfig`` (``sparsevis.schema.typed(EnvConfig, cfg, "env")``
            of a mapping, as ``batched.build_composer_env`` does): ``sensor.position`` (ray
            origin, base frame), ``terrain``, ``reward``, ``termination``, the time steps (the
            paper's 400 Hz and 100 Hz), ``spawn_height``, ``goal`` (the ``TerrainSpec.goals``
            key of success), ``init_noise``, ``privileged_obs`` (also observe ``privileged``).
        robot: the ``AnymalB`` entity.
        arena: the ``TerrainArena`` with its geom pool.
        fan: the ``RayFan`` sensor.
        task_sampler: draws each episode's ``TaskDraw``.
        terrain_levels: this robot's ``TerrainLevels`` (``env.terrain_levels``): obstacle sizes
            that follow its own successes; ``None`` (the paper) draws them from ``env.terrain``
            alone.
    """

    def __init__(
        self,
        cfg: EnvConfig,
        robot: AnymalB,
        arena: TerrainArena,
        fan: RayFan,
        task_sampler: TaskSampler,
        terrain_levels: TerrainLevels | None = None,
    ):
        _check_arguments(cfg, terrain_levels)
        self._robot = robot
        self._arena = arena
        self._fan = fan
        coeffs = dataclasses.asdict(cfg.reward)
        self._fall_penalty = float(coeffs.pop("fall_penalty"))
        collision_names = list(coeffs.pop("collision_bodies"))
        self._reward_cfg = coeffs  # the coefficients of rewards.REWARD_TERMS
        self._termination = dataclasses.asdict(cfg.termination)  # a mapping: envs/warp reads it so
        self._spawn_height = float(cfg.spawn_height)
        physics_dt, control_dt = float(cfg.physics_dt), float(cfg.control_dt)
        self._freejoint = arena.add_free_entity(robot).freejoint
        # The robot model's solver options (Menagerie's elliptic cones, impratio 100) belong to
        # the root model: attaching an entity does not carry its <option> over.
        option = arena.mjcf_model.option
        option.timestep = physics_dt
        option.cone = "elliptic"
        option.impratio = 100
        self.set_timesteps(control_timestep=control_dt, physics_timestep=physics_dt)
        self._site = robot.base.add("site", name="ray_origin", pos=tuple(cfg.sensor.position), size=(0.01,), group=4)
        contact_names = list(cfg.termination.contact_bodies)
        self._fatal_bodies = [robot.mjcf_model.find("body", n) for n in contact_names]
        self._penalised_bodies = [robot.mjcf_model.find("body", n) for n in collision_names]
        # The foot spheres hang off the shanks: their contacts are steps, not collisions.
        self._foot_geoms = [
            g for g in robot.mjcf_model.find_all("geom") if g.dclass is not None and g.dclass.dclass == "foot"
        ]
        self._control_dt = control_dt
        self._randomize = cfg.randomize
        self._push_every = push_steps(cfg.randomize, control_dt)
        self._randomizer: ModelRandomizer | None = None  # after_compile, where env.randomize is on
        self._mount: np.ndarray | None = None  # this episode's mount rotation, where pitched
        self._rng: np.random.Generator | None = None  # this episode's generator (the pushes')
        self._steps = 0
        # Feet are only looked at when the swing term counts (the paper's reward never does).
        self._track_feet = cfg.reward.c_feet_air_time != 0.0
        self._track_stumble = cfg.reward.c_feet_stumble != 0.0
        self._air_time = np.zeros(len(self._foot_geoms))
        self._last_foot_contact = np.zeros(len(self._foot_geoms), dtype=bool)
        self._task_observables = self._make_observables(int(round(control_dt / physics_dt)), cfg.privileged_obs)
        self._episodes = EpisodeDraws(
            task_sampler,
            cfg.terrain,
            cfg.goal,
            robot.nominal_pose,
            cfg.init_noise.joint_pos,
            cfg.init_noise.base_yaw,
            terrain_levels,
        )
        self._ep: Episode = self._episodes.placeholder()
        self._fallen = self._reached_goal = False
        self._last_x = self._last_y = 0.0
        self.last_reward_terms = np.zeros(len(REWARD_TERM_NAMES))
        self._episode = 0
        self._state: StateRow | dict = {}
        self._cos_max_tilt = math.cos(cfg.termination.max_tilt)

    def _make_observables(self, n_sub: int, privileged: bool) -> dict:
        """The task's observables, read once per control step of ``n_sub`` physics steps."""
        readers = {"proprio": self._proprio, "rays": self._rays}
        if privileged:
            readers["privileged"] = self._privileged
        observables = {k: observable.Generic(f, update_interval=n_sub) for k, f in readers.items()}
        for obs in observables.values():
            obs.enabled = True
        return observables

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
        self._base_id = int(physics.bind(self._robot.base).element_id)
        # The base and its four hips: where the height-above-terrain test looks down.
        hips = [self._robot.mjcf_model.find("body", n) for n in ("LF_HIP", "RF_HIP", "LH_HIP", "RH_HIP")]
        self._height_bodies = np.array([self._base_id, *(int(physics.bind(h).element_id) for h in hips)])
        self._site_id = int(physics.bind(self._site).element_id)
        ids = lambda elements: physics.bind(elements).element_id if elements else []  # noqa: E731
        c = self._contacts = ContactMasks.build(
            self._m,
            ids(self._arena.ground_geoms),
            ids(self._fatal_bodies),
            ids(self._penalised_bodies),
            ids(self._foot_geoms),
            self._track_feet,
            track_stumble=self._track_stumble,
        )
        # envs/warp/env.py reads the masks under these names.
        self._is_terrain, self._fatal_pair, self._is_penalised = c.is_terrain, c.fatal_pair, c.is_penalised
        self._geom_body, self._any_penalised, self._foot_slot = c.geom_body, c.any_penalised, c.foot_slot
        self._foot_radius = float(self._m.geom_size[c.foot_ids[0], 0]) if len(c.foot_ids) else 0.0
        self._velocity = np.zeros(6)  # mj_objectVelocity's output, reused (task_readout._feet_over_ground)
        fj = physics.bind(self._freejoint)
        self._qpos_adr, self._qvel_adr = int(fj.qposadr), int(fj.dofadr)
        joints = physics.bind(self._robot.joints)
        self._joint_qpos, self._joint_qvel = (
            np.asarray(joints.qposadr, dtype=int),
            np.asarray(joints.dofadr, dtype=int),
        )
        self._act_ids = np.asarray(physics.bind(self._robot.actuators).element_id, dtype=int)
        if randomizes(self._randomize):
            geoms = [*c.foot_ids, *ids(self._arena.ground_geoms)]
            self._randomizer = ModelRandomizer(self._m, geoms, self._base_id, self._act_ids)
        self._layout = MeasureLayout(
            self._qpos_adr,
            self._qvel_adr,
            self._joint_qpos,
            self._joint_qvel,
            self._act_ids,
            self._control_dt,
            self._reward_cfg,
            self._cos_max_tilt,
            float(self._termination["min_base_height"]),
        )
        # Views into this physics' data (valid until the next compile), read every step.
        data = self._d
        self._qpos_v, self._qvel_v, self._force_v = data.qpos, data.qvel, data.actuator_force
        self._base_xmat_v = data.xmat[self._base_id]
        self._site_xpos_v = data.site_xpos[self._site_id]
        self._ctrl_v = data.ctrl

    def set_task_sampler(self, sampler: TaskSampler) -> None:
        """Sampler for the next episodes (the curriculum's hook into the task)."""
        self._episodes.sampler = sampler

    def initialize_episode(self, physics, random_state):
        rng = np.random.default_rng(random_state.randint(2**31 - 1))
        ended = None
        if self._episode > 0:  # the episode that just ended moves its terrain level
            ended = (self._ep, self._episodes.end_of(self._ep, self._fallen, self._last_x, self._last_y))
        ep = self._ep = self._episodes.draw(rng, ended)
        self._arena.apply(physics, ep.terrain)
        if self._randomizer is not None:  # drawn after the episode: its draws stay the paper's
            dynamics = draw_dynamics(self._randomize, len(self._act_ids), rng)
            self._randomizer.apply(dynamics)
            self._mount = mount_rotation(dynamics.ray_pitch) if dynamics.ray_pitch else None
            self._rng, self._steps = rng, 0
        data = self._d
        q0 = self._qpos_adr
        data.qpos[q0 : q0 + 3] = (0.0, 0.0, self._spawn_height)
        data.qpos[q0 + 3 : q0 + 7] = (math.cos(ep.yaw / 2), 0.0, 0.0, math.sin(ep.yaw / 2))
        data.qpos[self._joint_qpos] = ep.joints
        data.qvel[:] = 0.0
        data.ctrl[self._act_ids] = self._robot.nominal_pose
        self._fallen = self._reached_goal = False
        self._last_x = self._last_y = 0.0
        self._air_time[:] = 0.0
        self._last_foot_contact[:] = False
        self._state = {}
        self._episode += 1
        self.last_reward_terms = np.zeros(len(REWARD_TERM_NAMES))

    def before_step(self, physics, action, random_state):
        self.set_joint_targets(self._robot.joint_targets(action))

    def set_joint_targets(self, q_des: np.ndarray) -> None:
        """The PD targets (rad) of ``before_step``, for a caller that mapped actions to targets
        for many robots at once with ``AnymalB.joint_targets`` (a pure, vectorised map)."""
        self._ctrl_v[self._act_ids] = q_des

    def after_step(self, physics, random_state):
        self.record_step(measure_tasks([self]).row(0))

    def record_step(self, state: StateRow) -> None:
        """Keep this task's row of the measurement of the control step just taken (by
        ``after_step``, or by a caller that measured many tasks at once with ``measure_tasks``)
        as ``state`` and ``last_reward_terms``, and what the episode keeps of a step: a fall,
        the base's x and y, the goal line, the feet's swing clock."""
        self._state = state
        self.last_reward_terms = state["terms"]
        self._air_time = np.array(state["air_time_next"])
        self._last_foot_contact = np.array(state["foot_contact"])
        self._fallen = bool(state["fallen"])
        x, y = float(state["base_pos"][0]), float(state["base_pos"][1])
        self._last_x, self._last_y = x, y
        if x >= self._ep.goal_x:
            self._reached_goal = True
        if self._push_every:
            self._push()

    def _push(self) -> None:
        """Every ``push_interval_s`` of the episode, set the base's planar velocity to a random
        one (legged_gym's push); the next control step starts from it."""
        self._steps += 1
        if self._steps % self._push_every == 0:
            v0 = self._qvel_adr
            self._d.qvel[v0 : v0 + 2] = draw_push(self._randomize, self._rng)

    def get_reward(self, physics):
        # composer asks right after after_step: the step's own measurement, whose swing terms
        # were computed on the clock before record_step advanced it.
        s = self._state
        return float(rewards.step_reward(s["terms"], s["fallen"], self._fall_penalty))

    def should_terminate_episode(self, physics):
        return self._fallen

    def get_discount(self, physics):
        return 0.0 if self._fallen else 1.0

    # -- observables --------------------------------------------------------------------------
    def observe(self, physics=None) -> tuple[np.ndarray, np.ndarray]:
        """(proprio, rays) of the current state, as the observables report them; the state's
        measurement becomes ``state`` (the batched env's reset reads it there)."""
        m = measure_tasks([self])
        self._state = m.row(0)
        return m.proprio[0], cast_rays([self])[0]

    # composer reads these after after_step and after a reset; each measures the state now.
    def _proprio(self, physics) -> np.ndarray:
        return measure_tasks([self]).proprio[0]

    def _rays(self, physics) -> np.ndarray:
        return cast_rays([self])[0]

    def _privileged(self, physics) -> np.ndarray:
        return privileged_observation([self], measure_tasks([self]).rows())[0]


def _check_arguments(cfg: EnvConfig, terrain_levels) -> None:
    """Refuse a config that is not an ``EnvConfig`` (or whose contact lists name no body of
    the robot: the schema's relations, for one built or edited by hand; ``typed()`` has
    checked one made of a mapping) and levels that are not ``TerrainLevels``."""
    if not isinstance(cfg, EnvConfig):
        raise TypeError(
            f"LocomotionTask takes the env config as an EnvConfig, not a {type(cfg).__name__}: "
            "sparsevis.schema.typed(EnvConfig, cfg, 'env') makes one of a mapping"
        )
    if terrain_levels is not None and not isinstance(terrain_levels, TerrainLevels):
        raise TypeError(f"terrain_levels is a TerrainLevels or None, not a {type(terrain_levels).__name__}")
    lists = {
        "reward": {"collision_bodies": list(cfg.reward.collision_bodies)},
        "termination": {"contact_bodies": list(cfg.termination.contact_bodies)},
    }
    check_rules(EnvConfig, lists, "env")
