"""The Warp backend (issue 17): the locomotion task for many worlds of one MuJoCo Warp model.

Needs the optional extra ``pip install -e '.[warp]'``; importing this package does not import
Warp (``WarpLocomotionEnv`` does, when built)."""

from sparsevis.envs.warp.env import BATCHED_GEOM_FIELDS, WarpLocomotionEnv, make_warp_env

__all__ = ["BATCHED_GEOM_FIELDS", "WarpLocomotionEnv", "make_warp_env"]
