"""``make_env``: the paper's environment from config, validated before anything is built."""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

from omegaconf import DictConfig

from sparsevis.envs.env_config import (  # noqa: F401 - re-exported: where make_env's callers find them
    default_env_config,
    sampler_from_config,
    upgrade_env_config,
    validate_env_config,
)
from sparsevis.envs.task_spec import TaskSampler
from sparsevis.schema import EnvConfig, retyped, typed
from sparsevis.schema.env import BACKENDS as ENV_BACKENDS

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


#: ``env.backend``: what steps the robots (``sparsevis.schema.env.BACKENDS``, its field's choices).
BACKENDS = ENV_BACKENDS


def make_env(
    cfg: EnvConfig | Mapping | DictConfig | None = None,
    *,
    seed: int = 0,
    task_sampler: TaskSampler | None = None,
    device: str = "cpu",
    initial_levels=None,
    **overrides: Any,
):
    """The batched TorchRL locomotion env (``batch_size == [num_envs]``).

    Args:
        cfg: an env config: a checked ``EnvConfig`` (a run's ``settings.env``), or a mapping
            (``cfg.env`` of a composed Hydra config, a saved config), checked here; the
            paper's defaults (``conf/env/paper.yaml``) when omitted.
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

    settings = _settings(cfg, overrides)
    sampler = task_sampler if task_sampler is not None else sampler_from_config(settings.task)
    if settings.backend == "warp":
        from sparsevis.envs.warp import WarpLocomotionEnv

        return WarpLocomotionEnv(
            settings, seed=seed, device=device, task_sampler=sampler, initial_levels=initial_levels
        )
    return LocomotionEnv(settings, sampler, seed=seed, device=device, initial_levels=initial_levels)


def _settings(cfg: EnvConfig | Mapping | DictConfig | None, overrides: Mapping[str, Any]) -> EnvConfig:
    """The checked ``EnvConfig`` of ``make_env``'s arguments: an ``EnvConfig`` with no shortcut
    as it is (a run's ``settings.env``, checked where it was made); otherwise ``cfg`` upgraded
    (a config saved before a key existed) with the shortcuts over it, checked once."""
    unknown = sorted(set(overrides) - set(_SHORTCUTS))
    if unknown:
        raise ValueError(f"make_env got unknown keyword {unknown[0]!r}; allowed: {sorted(_SHORTCUTS)}")
    if not overrides and cfg is not None:
        return retyped(EnvConfig, cfg, "env")
    if isinstance(cfg, EnvConfig):
        cfg = dataclasses.asdict(cfg)
    plain = default_env_config() if cfg is None else upgrade_env_config(cfg)
    for key, value in overrides.items():
        *parents, leaf = _SHORTCUTS[key]
        node = plain
        for p in parents:
            node = node[p]
        node[leaf] = value
    return typed(EnvConfig, plain, "env")
