"""The env config: the paper's defaults (``conf/make_env.yaml``), a config merged over its
schema (saved configs upgraded, every rule checked) and the default task sampler of
``env.task``. Below ``factory`` (``make_env``) and the Warp env, which both build from it."""

from __future__ import annotations

import copy
import functools
from typing import Mapping

from sparsevis.config import compose_plain
from sparsevis.envs.task_spec import FixedTerrainSampler, TaskSampler
from sparsevis.schema import EnvConfig, TaskConfig, checked
from sparsevis.schema.terrain import span


@functools.lru_cache(maxsize=1)
def _composed_default_env_config() -> dict:
    return compose_plain("make_env")["env"]


def default_env_config() -> dict:
    """The env config of ``conf/make_env.yaml`` (the paper's defaults) as a plain dict (a fresh
    copy; composed once per process, as composing costs ~0.3 s)."""
    return copy.deepcopy(_composed_default_env_config())


def upgrade_env_config(cfg: Mapping) -> dict:
    """An env config merged over its schema (``sparsevis.schema.EnvConfig``), as a plain dict.

    The one place where saved configs are upgraded: a policy file or run saved before a key
    existed gets the schema's default for it (``init_noise``, ``terrain_levels``, ``runaway``,
    the opt-in reward terms: the values that reproduce how it behaved, identical to the YAML).
    An unknown key, a missing one or a wrong type raises ``ConfigError`` (a ``ValueError``)
    naming the key and the value; an inf or nan anywhere first (``check_finite``), so that one in
    an integer key is named as such.
    """
    # checked refuses an inf or nan anywhere (every group, terrain and shortcuts: make_env(vx=nan))
    return checked(EnvConfig, cfg, "env")


#: The same check under the name its callers use: the schema's rules and relations
#: (``sparsevis/schema/``: ranges, a control step that is a multiple of the physics step, bodies
#: of the robot, courses that fit the arena, terrain levels that build, what the Warp backend
#: cannot do) and ``check_finite``, on a config merged over the schema.
validate_env_config = upgrade_env_config


def sampler_from_config(task: TaskConfig) -> TaskSampler:
    """The env's default task sampler from a checked ``env.task``."""
    return FixedTerrainSampler(
        terrain=task.terrain,
        vx=span(task.vx),  # a number or a [low, high] pair (the schema's span rule)
        vy=span(task.vy),
        zero_below=float(task.zero_below),
        yaw_ref=float(task.yaw_ref),
        yaw_lead=None if task.yaw_lead is None else float(task.yaw_lead),
    )
