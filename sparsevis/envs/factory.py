"""``make_env``: the paper's environment from config, validated before anything is built."""

from __future__ import annotations

import copy
import functools
import math
from typing import Any, Mapping

from omegaconf import DictConfig

from sparsevis.config import check_finite, check_keys, compose, to_container
from sparsevis.envs.rewards import OPT_IN_REWARD_DEFAULTS
from sparsevis.envs.runaway import DEFAULT_RUNAWAY, validate_runaway
from sparsevis.envs.task_spec import FixedTerrainSampler, TaskSampler
from sparsevis.envs.terrain import TERRAIN_KINDS, validate_terrain_config
from sparsevis.envs.terrain_levels import validate_terrain_levels

# make_env(**overrides) keywords and where they land in the env config.
_SHORTCUTS = {
    "num_envs": ("num_envs",),
    "terrain": ("task", "terrain"),
    "vx": ("task", "vx"),
    "vy": ("task", "vy"),
    "episode_length_s": ("episode_length_s",),
    "n_rays": ("sensor", "n_rays"),
}


@functools.lru_cache(maxsize=1)
def _composed_default_env_config() -> dict:
    return to_container(compose("make_env"))["env"]


def default_env_config() -> dict:
    """The env config of ``conf/make_env.yaml`` (the paper's defaults) as a plain dict (a fresh
    copy; composed once per process, as composing costs ~0.3 s)."""
    return copy.deepcopy(_composed_default_env_config())


#: Env keys added after policies and runs were first saved, with the value that reproduces
#: how those configs behaved; ``upgrade_env_config`` fills them into an older config.
ADDED_ENV_KEYS: dict[str, Any] = {"init_noise": {"joint_pos": 0.0, "base_yaw": 0.0}, "terrain_levels": None,
                                  **{f"reward.{k}": v for k, v in OPT_IN_REWARD_DEFAULTS.items()},
                                  "reward.collision_bodies": [], "privileged_obs": False,
                                  "runaway": dict(DEFAULT_RUNAWAY)}


def upgrade_env_config(cfg: Mapping) -> dict:
    """A copy of an env config with every key of :data:`ADDED_ENV_KEYS` it lacks filled in
    (a policy file or run saved before the key existed keeps its behaviour)."""
    cfg = dict(to_container(cfg))
    for path, value in ADDED_ENV_KEYS.items():  # "group.key" is a key inside a group
        *group, key = path.split(".")
        node = cfg
        if group:
            node = cfg[group[0]] = dict(cfg.get(group[0]) or {})
        if key not in node:
            node[key] = copy.deepcopy(value)
    return cfg


def _range(value, name: str) -> list[float]:
    if _is_number(value):
        return [float(value), float(value)]
    if not (isinstance(value, (list, tuple)) and len(value) == 2 and all(map(_is_number, value))):
        raise ValueError(f"env.task.{name}={value!r} must be a number or a [low, high] pair")
    lo, hi = (float(v) for v in value)
    if lo > hi:
        raise ValueError(f"env.task.{name}={[lo, hi]}: the lower bound exceeds the upper bound")
    return [lo, hi]


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _positive(path: str, value) -> None:
    if not (_is_number(value) and value > 0):
        raise ValueError(f"env.{path}={value!r} must be a number > 0")


def _vector(path: str, value, length: int) -> None:
    if not (isinstance(value, (list, tuple)) and len(value) == length and all(map(_is_number, value))):
        raise ValueError(f"env.{path}={value!r} must be a list of {length} numbers")


def validate_env_config(cfg: Mapping, reference: Mapping | None = None) -> None:
    """Raise ``ValueError`` naming the first bad key or value of an env config.

    Keys are checked both ways against ``reference`` (the YAML defaults: a typo and a missing
    key are both errors); values against what the robot, sensor, terrain and task can build.
    """
    from sparsevis.envs.robot import BODY_NAMES, SOURCES, JOINT_NAMES

    reference = default_env_config() if reference is None else reference
    cfg = upgrade_env_config(cfg)
    open_keys = ("env.terrain", "env.terrain_levels", "env.runaway")  # checked by their own validators below
    check_keys(cfg, reference, "env", open_keys=open_keys)
    check_keys(reference, cfg, "env", open_keys=open_keys, missing=True)
    check_finite(cfg, "env")  # every group, terrain and shortcuts (make_env(vx=nan)) included
    n = cfg["num_envs"]
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise ValueError(f"env.num_envs={n!r} must be an integer >= 1")
    for key in ("physics_dt", "control_dt", "episode_length_s", "spawn_height"):
        _positive(key, cfg[key])
    ratio = cfg["control_dt"] / cfg["physics_dt"]
    if abs(ratio - round(ratio)) > 1e-6:
        raise ValueError(f"env.control_dt={cfg['control_dt']} must be a multiple of "
                         f"env.physics_dt={cfg['physics_dt']}")
    noise = cfg["init_noise"]
    for key, high in (("joint_pos", 0.5), ("base_yaw", math.pi)):
        if not (_is_number(noise[key]) and 0 <= noise[key] <= high):
            raise ValueError(f"env.init_noise.{key}={noise[key]!r} must be a number in [0, {high:g}] rad")
    r = cfg["robot"]
    if r["source"] not in SOURCES:
        raise ValueError(f"env.robot.source={r['source']!r}; allowed: {list(SOURCES)}")
    for key in ("kp", "kd", "torque_limit", "action_scale", "action_clip"):
        _positive(f"robot.{key}", r[key])
    _vector("robot.nominal_pose", r["nominal_pose"], len(JOINT_NAMES))
    if r["foot_condim"] not in (1, 3, 4, 6):
        raise ValueError(f"env.robot.foot_condim={r['foot_condim']!r}; allowed: 1, 3, 4, 6")
    s = cfg["sensor"]
    if not (isinstance(s["n_rays"], int) and not isinstance(s["n_rays"], bool) and s["n_rays"] >= 2):
        raise ValueError(f"env.sensor.n_rays={s['n_rays']!r} must be an integer >= 2")
    if not (_is_number(s["fov_deg"]) and 0 < s["fov_deg"] < 90):
        raise ValueError(f"env.sensor.fov_deg={s['fov_deg']!r} must be a number in (0, 90) degrees")
    _positive("sensor.max_distance", s["max_distance"])
    _vector("sensor.position", s["position"], 3)
    terrain = cfg["task"]["terrain"]
    if terrain not in TERRAIN_KINDS:
        raise ValueError(f"env.task.terrain={terrain!r} is not a terrain; allowed: {list(TERRAIN_KINDS)}")
    sampler_from_config(cfg["task"])  # command ranges
    validate_terrain_config(cfg["terrain"])
    validate_terrain_levels(cfg["terrain_levels"], cfg["terrain"])
    validate_runaway(cfg["runaway"])
    if not isinstance(cfg["privileged_obs"], bool):
        raise ValueError(f"env.privileged_obs={cfg['privileged_obs']!r} must be true or false")
    if cfg["goal"] not in ("end", "first_block"):
        raise ValueError(f"env.goal={cfg['goal']!r}; allowed: ['end', 'first_block']")
    for key, value in cfg["reward"].items():
        if key != "collision_bodies" and not _is_number(value):
            raise ValueError(f"env.reward.{key}={value!r} must be a number")
    c_collision, collision_bodies = cfg["reward"]["c_collision"], cfg["reward"]["collision_bodies"]
    if c_collision > 0:
        raise ValueError(f"env.reward.c_collision={c_collision!r} must be <= 0 (a cost per contact)")
    if not (isinstance(collision_bodies, (list, tuple)) and all(b in BODY_NAMES for b in collision_bodies)):
        raise ValueError(f"env.reward.collision_bodies={collision_bodies!r} must list bodies of the robot; "
                         f"allowed: {list(BODY_NAMES)}")
    if c_collision != 0 and not collision_bodies:
        raise ValueError(f"env.reward.c_collision={c_collision!r} with no env.reward.collision_bodies "
                         "counts nothing; list the bodies (e.g. +contacts=legged_gym)")
    if cfg["reward"]["c_feet_air_time"] < 0:
        raise ValueError(f"env.reward.c_feet_air_time={cfg['reward']['c_feet_air_time']!r} must be >= 0 "
                         "(a reward for swings longer than feet_air_time_threshold)")
    _positive("reward.feet_air_time_threshold", cfg["reward"]["feet_air_time_threshold"])
    if cfg["reward"]["feet_air_time_min_command"] < 0:
        raise ValueError(f"env.reward.feet_air_time_min_command={cfg['reward']['feet_air_time_min_command']!r} "
                         "must be >= 0 (m/s)")
    t = cfg["termination"]
    _positive("termination.min_base_height", t["min_base_height"])
    if not (_is_number(t["max_tilt"]) and 0 < t["max_tilt"] <= math.pi):
        raise ValueError(f"env.termination.max_tilt={t['max_tilt']!r} must lie in (0, pi] rad")
    unknown = [b for b in t["contact_bodies"] if b not in BODY_NAMES]
    if unknown:
        raise ValueError(f"env.termination.contact_bodies names {unknown}, not bodies of the robot; "
                         f"allowed: {list(BODY_NAMES)}")


def sampler_from_config(task_cfg: Mapping) -> TaskSampler:
    """The env's default task sampler from ``env.task``."""
    return FixedTerrainSampler(
        terrain=task_cfg["terrain"], vx=tuple(_range(task_cfg["vx"], "vx")),
        vy=tuple(_range(task_cfg["vy"], "vy")), zero_below=float(task_cfg["zero_below"]),
        yaw_ref=float(task_cfg["yaw_ref"]),
        yaw_lead=None if task_cfg["yaw_lead"] is None else float(task_cfg["yaw_lead"]),
    )


def make_env(cfg: Mapping | DictConfig | None = None, *, seed: int = 0,
             task_sampler: TaskSampler | None = None, device: str = "cpu", initial_levels=None,
             **overrides: Any):
    """The batched TorchRL locomotion env (``batch_size == [num_envs]``).

    Args:
        cfg: an env config (``cfg.env`` of a composed Hydra config); the paper's defaults
            (``conf/env/paper.yaml``) when omitted.
        seed: sub-environment ``i`` is seeded with ``seed + i``.
        task_sampler: draws each episode's terrain and command; by default ``env.task``.
        initial_levels: ``[num_envs, len(TERRAIN_KINDS)]`` terrain levels to start from (with
            ``env.terrain_levels``; e.g. ``("task", "levels")`` of an earlier env or run).
        **overrides: shortcuts for common knobs: ``num_envs``, ``terrain``, ``vx``, ``vy``
            (a number or a [low, high] range), ``episode_length_s``, ``n_rays``.

    Example:
        >>> env = make_env(num_envs=4, terrain="stairs", vx=0.6)
        >>> td = env.rollout(3)
        >>> td["rays"].shape
        torch.Size([4, 3, 11])
    """
    from sparsevis.envs.batched import LocomotionEnv

    reference = default_env_config()
    cfg = reference if cfg is None else upgrade_env_config(cfg)
    cfg = {k: (dict(v) if isinstance(v, dict) else v) for k, v in cfg.items()}
    for key, value in overrides.items():
        if key not in _SHORTCUTS:
            raise ValueError(f"make_env got unknown keyword {key!r}; allowed: {sorted(_SHORTCUTS)}")
        *parents, leaf = _SHORTCUTS[key]
        node = cfg
        for p in parents:
            node[p] = dict(node[p])
            node = node[p]
        node[leaf] = value
    validate_env_config(cfg, reference)
    sampler = task_sampler if task_sampler is not None else sampler_from_config(cfg["task"])
    if initial_levels is not None and cfg["terrain_levels"] is None:
        raise ValueError("make_env got initial_levels but env.terrain_levels is null")
    return LocomotionEnv(cfg, sampler, seed=seed, device=device, initial_levels=initial_levels)
