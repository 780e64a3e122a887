"""Schema of the ``env`` group (``conf/env/paper.yaml`` and what it mounts).

Field order follows the composed YAML (robot, sensor and terrain come from the defaults list
first), so a composed or upgraded config keeps its key order. Fields without a default are
``MISSING``: the YAML files hold every default. The keys added after policies and runs were
first saved (``init_noise``, ``terrain_levels``, ``runaway``, ``randomize``, the opt-in reward
terms, ``privileged_obs``) have
defaults here, identical to the YAML (a test pins them equal): merging an old saved config
over this schema fills them with the values that reproduce how it behaved
(:func:`sparsevis.schema.upgrade_env_config`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional

import numpy as np
from omegaconf import MISSING

from .rules import ConfigError, Relation, check_rules, is_multiple, ruled, tagged

from .robot import BODY_NAMES, RobotConfig
from .sensor import SensorConfig
from .terrain import KINDS, TerrainConfig


@dataclass
class InitNoiseConfig:
    joint_pos: float = ruled(0.0, ge=0, le=0.5, unit="rad")
    base_yaw: float = ruled(0.0, ge=0, le=math.pi, unit="rad")


def _episode_range(identity: float, **rule: Any) -> Any:
    """A ``[low, high]`` field drawn uniformly per episode; ``[identity, identity]`` is off."""
    return ruled(default_factory=lambda: [identity, identity], length=2, each=True, **rule)


def _ordered(key: str) -> Relation:
    return Relation((key,), lambda pair: pair[0] <= pair[1], f"{{{key}}} must be [low, high] with low <= high")


@dataclass
class RandomizeConfig:
    """Domain randomisation, off by default (not the paper's; legged_gym's and Isaac Lab's
    kinds): per episode, uniform in each ``[low, high]``, a ground friction scale, a payload
    on the base, a motor strength per joint and a pitch offset of the ray fan's mount; and a
    push (a random planar base velocity) every ``push_interval_s``."""

    friction_scale: List[float] = _episode_range(1.0, gt=0, le=5)  # x the sliding friction of feet and terrain
    payload_kg: List[float] = _episode_range(0.0, ge=-10, le=50, unit="kg")  # added to the base's mass
    motor_strength: List[float] = _episode_range(1.0, gt=0, le=2)  # x each joint's torque (gains and limit)
    ray_pitch_deg: List[float] = _episode_range(0.0, ge=-30, le=30, unit="deg")  # > 0: the fan tilts down
    push_interval_s: float = ruled(0.0, ge=0, unit="s")  # 0: no pushes
    push_velocity: float = ruled(0.0, ge=0, le=5, unit="m/s")  # the largest planar speed a push sets

    RELATIONS = (
        *(_ordered(k) for k in ("friction_scale", "payload_kg", "motor_strength", "ray_pitch_deg")),
        Relation(
            ("push_interval_s", "push_velocity"),
            lambda interval, speed: (interval > 0) == (speed > 0),
            "{push_interval_s} and {push_velocity} are both above 0 (pushes) or both 0 (none)",
        ),
    )


#: ``RandomizeConfig``'s identity: the paper's dynamics.
NO_RANDOMIZATION = dataclasses.asdict(RandomizeConfig())


def randomizes(randomize: Any) -> bool:
    """Whether an ``env.randomize`` (a mapping or a ``RandomizeConfig``) changes anything."""
    values = dataclasses.asdict(randomize) if dataclasses.is_dataclass(randomize) else dict(randomize or {})
    values = {k: v if isinstance(v, (int, float)) else list(v) for k, v in values.items()}  # ranges as lists
    return {**NO_RANDOMIZATION, **values} != NO_RANDOMIZATION


@dataclass
class RunawayConfig:
    max_speed: float = ruled(50.0, gt=0, unit="m/s")
    min_height: float = -1.0  # m
    max_height: float = 20.0  # m

    RELATIONS = (
        Relation(("min_height", "max_height"), lambda low, high: low < high, "{min_height} must be below {max_height}"),
    )


def _bad_level_pair(params: Mapping) -> dict | None:
    """The first ``params.<kind>.<name>`` that is not an ``[easiest, hardest]`` pair with
    ``0 <= easiest <= hardest`` (``{"at": "stairs.riser", "pair": [...]}``), else ``None``."""
    for kind, ranges in params.items():
        for name, pair in ranges.items():
            if not (len(pair) == 2 and 0 <= pair[0] <= pair[1]):
                return {"at": f"{kind}.{name}", "pair": pair}
    return None


def _unknown_level_param(params: Mapping) -> dict | None:
    """The first ``params.<kind>`` that is no obstacle terrain (``{"at": "flat"}``) or
    ``params.<kind>.<name>`` that is no parameter of its kind, else ``None``."""
    for kind, ranges in params.items():
        if kind not in KINDS or kind == "flat":
            return {"at": kind, "why": "not an obstacle terrain", "allowed": [k for k in KINDS if k != "flat"]}
        names = sorted(f.name for f in dataclasses.fields(KINDS[kind]))
        for name in ranges:
            if name not in names:
                return {"at": f"{kind}.{name}", "why": f"{kind} has no parameter {name!r}", "allowed": names}
    return None


# What both rules of env.terrain_levels say of their params.
_LEVEL_PARAMS = (
    Relation(("params",), bool, "{params} must map terrain kinds to {{parameter: [easiest, hardest]}}"),
    Relation(
        ("params",),
        lambda params: _bad_level_pair(params) is None,
        "{params.key}.{at}={pair!r} must be an [easiest, hardest] pair with 0 <= easiest <= hardest",
        facts=_bad_level_pair,
    ),
    Relation(
        ("params",),
        lambda params: _unknown_level_param(params) is None,
        "{params.key}.{at}: {why}; allowed: {allowed}",
        facts=_unknown_level_param,
    ),
)


@dataclass
class ProgressLevelsConfig:
    """``env.terrain_levels`` with rule ``progress`` (the default rule)."""

    rule: str = "progress"
    n_levels: int = ruled(ge=1, integer=True)
    start_level: int = MISSING
    promote_distance: float = ruled(gt=0, unit="m")
    params: Dict[str, Dict[str, List[float]]] = MISSING
    # The share of a kind's episodes drawn at a random lower level, which move no level.
    revisit_fraction: float = ruled(0.0, ge=0, lt=1)

    RELATIONS = (
        Relation(
            ("start_level", "n_levels"),
            lambda level, n: 0 <= level < n,
            "{start_level} must be an integer in [0, {top}]",
            facts=lambda level, n: {"top": n - 1},
        ),
        *_LEVEL_PARAMS,
    )


#: legged_gym's promotion line: past half the course length (``distance > env_length / 2``).
LEGGED_GYM_PROMOTE_FRACTION = 0.5


@dataclass
class LeggedGymLevelsConfig:
    """``env.terrain_levels`` with rule ``legged_gym``; no ``max_init_level``: ``n_levels // 2``."""

    rule: str = "legged_gym"
    n_levels: int = ruled(ge=1, integer=True)
    max_init_level: Optional[int] = None
    # Promote past this fraction of the course length: legged_gym's 1/2; 1 = past the course's end.
    promote_fraction: float = ruled(LEGGED_GYM_PROMOTE_FRACTION, gt=0, le=1)
    params: Dict[str, Dict[str, List[float]]] = MISSING
    # The share of a kind's episodes drawn at a random lower level, which move no level.
    revisit_fraction: float = ruled(0.0, ge=0, lt=1)

    RELATIONS = (
        Relation(
            ("max_init_level", "n_levels"),
            lambda level, n: level is None or 0 <= level < n,
            "{max_init_level} must be an integer in [0, {top}]",
            facts=lambda level, n: {"top": n - 1},
        ),
        *_LEVEL_PARAMS,
    )


#: The schema of each rule of ``env.terrain_levels`` (its keys depend on ``rule``).
TERRAIN_LEVELS_SCHEMAS = {"progress": ProgressLevelsConfig, "legged_gym": LeggedGymLevelsConfig}


def _level_outside(rows: Any, levels: Mapping) -> dict | None:
    """The first start level (``{"robot", "kind", "level", "top"}``) of a kind with levels
    (``params``) outside ``[0, n_levels - 1]``, else ``None``."""
    top = levels["n_levels"] - 1
    for robot, row in enumerate(np.asarray(rows).tolist()):
        for kind, level in zip(KINDS, row):
            if kind in levels["params"] and not 0 <= level <= top:
                return {"robot": robot, "kind": kind, "level": level, "top": top}
    return None


def _saved_shape_holds(entry: Mapping, n: int) -> bool:
    shape = np.shape(entry["levels"])
    return len(shape) == 2 and shape[0] == n and shape[1] == len(entry["kinds"])


@dataclass
class StartLevels:
    """The robots' terrain levels given beside the env config, held to its ``terrain_levels``
    before any robot is built: ``make_env(initial_levels=...)`` (``[num_envs, len(KINDS)]``, -1
    for a kind without levels), one robot's row (``TerrainLevels(initial=...)``, as ``[1,
    len(KINDS)]``) or a ``last.pt``'s ``checkpoint_levels`` (``{"kinds", "levels"}``, one row
    per robot). Not a config group: its keys are the arguments' names, and ``env`` the env
    config's keys they are read against (``num_envs``, ``terrain_levels``, ``episode_length_s``);
    a relation whose key is left out is not checked."""

    env: Any = None
    initial_levels: Any = None
    checkpoint_levels: Any = None

    RELATIONS = (
        Relation(
            ("initial_levels", "env.terrain_levels"),
            lambda rows, levels: rows is None or levels is not None,
            "{initial_levels.key} given but {terrain_levels} (no terrain levels to start from)",
        ),
        Relation(
            ("initial_levels",),
            lambda rows: rows is None or (np.ndim(rows) == 2 and np.shape(rows)[1] == len(KINDS)),
            "{initial_levels.key} of shape {shape} must hold one level per terrain kind {kinds}",
            facts=lambda rows: {"shape": list(np.shape(rows)), "kinds": list(KINDS)},
        ),
        Relation(
            ("initial_levels", "env.num_envs"),
            lambda rows, n: rows is None or len(rows) == n,
            "{initial_levels.key} of shape {shape} must be [{num_envs}, {kinds} terrain kinds]",
            facts=lambda rows, n: {"shape": list(np.shape(rows)), "kinds": len(KINDS)},
        ),
        Relation(
            ("initial_levels", "env.terrain_levels"),
            lambda rows, levels: rows is None or _level_outside(rows, levels) is None,
            "{initial_levels.key}: robot {robot}'s level of {kind}={level} must lie in [0, {top}] "
            "({terrain_levels.key}.n_levels={n_levels})",
            facts=lambda rows, levels: {**_level_outside(rows, levels), "n_levels": levels["n_levels"]},
        ),
        # Rule legged_gym demotes a robot that walked less than half the commanded distance.
        Relation(
            ("env.terrain_levels", "env.episode_length_s"),
            lambda levels, length: (
                levels is None or levels.get("rule", "progress") != "legged_gym" or (length is not None and length > 0)
            ),
            "{episode_length_s}: rule legged_gym of {terrain_levels.key} needs the episode length (s, > 0)",
        ),
        Relation(
            ("checkpoint_levels", "env.num_envs"),
            lambda entry, n: entry is None or _saved_shape_holds(entry, n),
            "{checkpoint_levels.key} of shape {shape} must hold one row per robot ({num_envs}) and one "
            "column per kind {kinds}",
            facts=lambda entry, n: {"shape": list(np.shape(entry["levels"])), "kinds": entry["kinds"]},
        ),
    )


def start_levels_view(env: "EnvConfig") -> dict:
    """What ``StartLevels``' relations read of a checked ``EnvConfig``, as the plain mapping they
    read it from (``num_envs``, ``terrain_levels``, ``episode_length_s``)."""
    return {
        "num_envs": env.num_envs,
        "terrain_levels": env.terrain_levels,  # a tagged union: its plain mapping (``tagged``)
        "episode_length_s": env.episode_length_s,
    }


def level_range(easiest: float, hardest: float, level: int, n_levels: int) -> list[float]:
    """The ``[low, high]`` slice of ``[easiest, hardest]`` that ``level`` draws from."""
    width = (hardest - easiest) / n_levels
    return [easiest + width * level, easiest + width * (level + 1)]


def terrain_at_level(base: Mapping, kind: str, ranges: Mapping, level: int, n_levels: int) -> dict:
    """``base`` (``env.terrain``) with ``kind``'s parameters of ``ranges`` (``{name: [easiest,
    hardest]}``) narrowed to ``level``'s slice."""
    narrowed = {p: level_range(a, b, level, n_levels) for p, (a, b) in ranges.items()}
    return {**base, kind: {**(base.get(kind) or {}), **narrowed}}


def _unbuildable_level(levels: Mapping | None, terrain: Mapping) -> dict | None:
    """The first of the easiest and the hardest level whose narrowed terrain config breaks a
    rule of ``TerrainConfig`` (``{"level", "kind", "error"}``), else ``None``."""
    if levels is None:
        return None
    n_levels, params = levels["n_levels"], levels["params"]
    for level in (0, n_levels - 1):
        for kind, ranges in params.items():
            try:
                check_rules(TerrainConfig, terrain_at_level(terrain, kind, ranges, level, n_levels), "env.terrain")
            except ConfigError as err:
                return {"level": level, "kind": kind, "error": err}
    return None


#: ``env.backend``: what steps the robots (both are the same composer Task, pinned equal by tests).
BACKENDS = ("mujoco", "warp")


@dataclass
class TaskConfig:
    terrain: str = ruled(choices=tuple(KINDS))
    vx: Any = ruled(span=True)  # m/s; a number or a [low, high] pair (OmegaConf 2.3 has no Union of the two)
    vy: Any = ruled(span=True)
    zero_below: float = ruled(ge=0, unit="m/s")  # |vx| below it is 0
    yaw_ref: float = MISSING
    yaw_lead: Optional[float] = MISSING


#: The reward coefficients whose terms read the terrain under the hips or the feet against it,
#: each with the config option that sets it; the Warp env has no terrain query yet.
TERRAIN_QUERY_COSTS = {
    "c_base_height": "base_height=sinking",
    "c_hip_height": "base_height=hips",
    "c_feet_stumble": "feet_stumble=legged_gym",
    "c_feet_clearance": "feet_clearance=swing",
}


def _bodies_of_the_robot(key: str) -> Relation:
    """``key`` (a list of body names) names bodies of the robot only."""
    return Relation(
        (key,),
        lambda bodies: set(bodies) <= set(BODY_NAMES),
        f"{{{key}}} names {{unknown}}, not bodies of the robot; allowed: {list(BODY_NAMES)}",
        facts=lambda bodies: {"unknown": [b for b in bodies if b not in BODY_NAMES]},
    )


@dataclass
class RewardConfig:
    c_tau: float = MISSING
    c_qdot: float = MISSING
    c_orient: float = MISSING
    c_v: float = MISSING
    c_psi: float = MISSING
    psi_clip: float = MISSING
    v_ref_min: float = MISSING
    fall_penalty: float = MISSING
    c_collision: float = ruled(0.0, le=0)  # a cost per contact
    collision_bodies: List[str] = field(default_factory=list)
    c_feet_air_time: float = ruled(0.0, ge=0)  # a reward for swings longer than the threshold
    feet_air_time_threshold: float = ruled(0.5, gt=0, unit="s")
    feet_air_time_min_command: float = ruled(0.1, ge=0, unit="m/s")
    c_base_height: float = ruled(0.0, le=0, unit="1/m^2")  # a cost on sinking below the target
    base_height_target: float = ruled(0.45, gt=0, unit="m")  # above the ground under the hips
    c_hip_height: float = ruled(0.0, le=0, unit="1/m^2")  # a cost on each hip sinking below the target
    hip_height_target: float = ruled(0.45, gt=0, unit="m")  # each hip above the ground under it
    c_feet_stumble: float = ruled(0.0, le=0)  # a cost per step on which a foot pushes into a riser face
    c_feet_clearance: float = ruled(0.0, le=0, unit="1/m")  # a cost on moving feet below the target
    feet_clearance_target: float = ruled(0.1, gt=0, unit="m")  # a foot's lowest point above the terrain under it

    RELATIONS = (
        Relation(
            ("c_collision", "collision_bodies"),
            lambda cost, bodies: cost == 0 or bool(bodies),
            "{c_collision} with no {collision_bodies.key} counts nothing; list the bodies (e.g. +contacts=legged_gym)",
        ),
        _bodies_of_the_robot("collision_bodies"),
    )


@dataclass
class TerminationConfig:
    min_base_height: float = ruled(gt=0, unit="m")
    max_tilt: float = ruled(gt=0, le=math.pi, unit="rad")
    contact_bodies: List[str] = MISSING

    RELATIONS = (_bodies_of_the_robot("contact_bodies"),)


@dataclass
class EnvConfig:
    robot: RobotConfig = MISSING
    sensor: SensorConfig = MISSING
    terrain: TerrainConfig = MISSING
    num_envs: int = ruled(ge=1, integer=True)
    physics_dt: float = ruled(gt=0, unit="s")
    control_dt: float = ruled(gt=0, unit="s")
    episode_length_s: float = ruled(gt=0, unit="s")
    spawn_height: float = ruled(gt=0, unit="m")
    init_noise: InitNoiseConfig = field(default_factory=InitNoiseConfig)
    goal: str = ruled(choices=("end", "first_block"))
    privileged_obs: bool = False  # added after policies were saved: the asymmetric critic's input
    backend: str = ruled("mujoco", choices=BACKENDS)  # added after policies were saved
    # null or a mapping whose keys depend on its rule (progress | legged_gym), held to that
    # rule's schema of TERRAIN_LEVELS_SCHEMAS (rules.Tagged). Any, not Optional[Dict[str, Any]]:
    # OmegaConf 2.3 cannot merge a mapping into a null typed dict
    # (env.terrain_levels={n_levels: 10, ...} on the command line fails with AttributeError).
    terrain_levels: Any = tagged("rule", TERRAIN_LEVELS_SCHEMAS, default="progress")
    runaway: RunawayConfig = field(default_factory=RunawayConfig)
    randomize: RandomizeConfig = field(default_factory=RandomizeConfig)  # added after policies were saved
    task: TaskConfig = MISSING
    reward: RewardConfig = MISSING
    termination: TerminationConfig = MISSING

    RELATIONS = (
        Relation(("control_dt", "physics_dt"), is_multiple, "{control_dt} must be a multiple of {physics_dt}"),
        # The easiest and the hardest level must both be terrains the generators can build.
        Relation(
            ("terrain_levels", "terrain"),
            lambda levels, terrain: _unbuildable_level(levels, terrain) is None,
            "{terrain_levels.key}: level {level} of {kind} is not a valid terrain: {error}",
            facts=_unbuildable_level,
        ),
        # What the Warp env cannot do yet (envs/warp), refused wherever an env config is checked.
        Relation(
            ("backend", "privileged_obs"),
            lambda backend, privileged: backend != "warp" or not privileged,
            "{privileged_obs.key}=true (the asymmetric critic, +critic=privileged) is not implemented on "
            "{backend.key}=warp; allowed there: false",
        ),
        *(
            Relation(
                ("backend", f"reward.{key}"),
                lambda backend, cost: backend != "warp" or not cost,
                f"{{{key}}} (+{option}) is not implemented on {{backend.key}}=warp; allowed there: 0",
            )
            for key, option in TERRAIN_QUERY_COSTS.items()
        ),
        Relation(
            ("backend", "randomize"),
            lambda backend, randomize: backend != "warp" or not randomizes(randomize),
            "env.randomize (domain randomisation) is not implemented on {backend.key}=warp; allowed there: its defaults",
        ),
    )
