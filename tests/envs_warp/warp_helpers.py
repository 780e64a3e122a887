"""Both backends built from one config, for the equivalence tests."""

from __future__ import annotations

import numpy as np

from sparsevis.envs import make_env
from sparsevis.envs.factory import default_env_config


def config(terrain: str, num_envs: int, **env) -> dict:
    cfg = default_env_config()
    cfg["num_envs"] = num_envs
    cfg["task"] = {**cfg["task"], "terrain": terrain, "vx": [0.3, 0.7]}
    cfg.update(env)
    return cfg


def pair(terrain: str, num_envs: int = 2, seed: int = 3, **env):
    """(CPU env, Warp env) of one config and seed."""
    from sparsevis.envs.warp import WarpLocomotionEnv

    cfg = config(terrain, num_envs, **env)
    return make_env(cfg, seed=seed), WarpLocomotionEnv(cfg, seed=seed, device="cpu")


def cpu_state(cpu_env):
    """(qpos, qvel, qacc_warmstart) of every sub-env, stacked."""
    datas = [e.physics.data.ptr for e in cpu_env.composer_envs]
    return (
        np.stack([d.qpos for d in datas]),
        np.stack([d.qvel for d in datas]),
        np.stack([d.qacc_warmstart for d in datas]),
    )
