"""``make_env``: the paper's environment from config, validated before anything is built."""

from __future__ import annotations

import copy
import functools
from typing import Any, Mapping

from omegaconf import DictConfig

from sparsevis.config import compose, to_container
from sparsevis.envs.task_spec import FixedTerrainSampler, TaskSampler
from sparsevis.schema import EnvConfig, checked
from sparsevis.schema.env import BACKENDS as ENV_BACKENDS
from sparsevis.schema.terrain import span

# make_env(**overrides) keywords and where they land in the env config.
_SHORTCUTS = {
    "num_envs": ("num_envs",),
    "terrain": ("task", "terrain"),
    "vx": ("task", "vx"),
    "vy": ("task", "vy"),
    "episode_length_s": ("episode_length_s",),
    "n_rays": ("sensor", "n_rays"),
    "backend": ("backend",),
}


@functools.lru_cache(maxsize=1)
def _composed_default_env_config() -> dict:
    return to_container(compose("make_env"))["env"]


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
    return checked(EnvConfig, to_container(cfg), "env")


#: The same check under the name its callers use: the schema's rules and relations
#: (``sparsevis/schema/``: ranges, a control step that is a multiple of the physics step, bodies
#: of the robot, courses that fit the arena, terrain levels that build, what the Warp backend
#: cannot do) and ``check_finite``, on a config merged over the schema.
validate_env_config = upgrade_env_config


def sampler_from_config(task_cfg: Mapping) -> TaskSampler:
    """The env's default task sampler from ``env.task``."""
    return FixedTerrainSampler(
        terrain=task_cfg["terrain"],
        vx=span(task_cfg["vx"]),  # a number or a [low, high] pair (the schema's span rule)
        vy=span(task_cfg["vy"]),
        zero_below=float(task_cfg["zero_below"]),
        yaw_ref=float(task_cfg["yaw_ref"]),
        yaw_lead=None if task_cfg["yaw_lead"] is None else float(task_cfg["yaw_lead"]),
    )


#: ``env.backend``: what steps the robots (``sparsevis.schema.env.BACKENDS``, its field's choices).
BACKENDS = ENV_BACKENDS


def make_env(
    cfg: Mapping | DictConfig | None = None,
    *,
    seed: int = 0,
    task_sampler: TaskSampler | None = None,
    device: str = "cpu",
    initial_levels=None,
    **overrides: Any,
):
    """The batched TorchRL locomotion env (``batch_size == [num_envs]``).

    Args:
        cfg: an env config (``cfg.env`` of a composed Hydra config); the paper's defaults
            (``conf/env/paper.yaml``) when omitted.
        seed: sub-environment ``i`` is seeded with ``seed + i``.
        task_sampler: draws each episode's terrain and command; by default ``env.task``.
        initial_levels: ``[num_envs, len(TERRAIN_KINDS)]`` terrain levels to start from (with
            ``env.terrain_levels``; e.g. ``("task", "levels")`` of an earlier env or run).
        device: where the output tensors live; with ``env.backend=warp`` also where the
            worlds are stepped (``"cuda"``, or ``"cpu"``: Warp's CPU device, for tests).
        **overrides: shortcuts for common knobs: ``num_envs``, ``terrain``, ``vx``, ``vy``
            (a number or a [low, high] range), ``episode_length_s``, ``n_rays``, ``backend``.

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
    cfg = validate_env_config(cfg)
    sampler = task_sampler if task_sampler is not None else sampler_from_config(cfg["task"])
    if cfg["backend"] == "warp":
        from sparsevis.envs.warp import WarpLocomotionEnv

        return WarpLocomotionEnv(cfg, seed=seed, device=device, task_sampler=sampler, initial_levels=initial_levels)
    return LocomotionEnv(cfg, sampler, seed=seed, device=device, initial_levels=initial_levels)
