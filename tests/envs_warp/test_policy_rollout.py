"""End to end: the shipped policy walks in the Warp env through the sensor pipeline, as far
as in the CPU env (free-running; the backends' float32/float64 trajectories drift apart, so
this compares outcomes, not states)."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs import TransformedEnv

from _extras import need

need("mujoco_warp")

pytestmark = pytest.mark.slow

STEPS = 120  # 1.2 s at 100 Hz


def _walk(env, policy, tcfg):
    from sparsevis.transforms import sensor_pipeline

    tenv = TransformedEnv(env, sensor_pipeline(tcfg))
    td = tenv.reset()
    x0 = td["base_pos"][:, 0].clone()
    falls = 0
    for _ in range(STEPS):
        td = policy.act(td)
        out, td = tenv.step_and_maybe_reset(td)
        falls += int(out["next", "terminated"].sum())
        assert torch.isfinite(out["next", "proprio"]).all()
    return falls, (out["next", "base_pos"][:, 0] - x0)


def test_shipped_policy_walks_as_on_cpu():
    import sparsevis
    from sparsevis.envs import make_env
    from sparsevis.envs.factory import upgrade_env_config
    from sparsevis.envs.warp import WarpLocomotionEnv

    policy = sparsevis.load_policy("anymal_b_delta")
    cfg = upgrade_env_config(policy.env_cfg)
    cfg["num_envs"] = 3
    cfg["task"] = {**cfg["task"], "terrain": "flat", "vx": 0.6, "vy": 0.0}
    tcfg = policy.transforms_cfg  # the delta policy's: clipped rays, no noise
    falls_w, dx_w = _walk(WarpLocomotionEnv(cfg, seed=0, device="cpu"), policy, tcfg)
    falls_c, dx_c = _walk(make_env(cfg, seed=0), policy, tcfg)
    assert falls_w == falls_c == 0
    # 0.6 m/s for 1.2 s, from standing: both walk about as far
    assert (dx_c > 0.35).all() and (dx_w > 0.35).all()
    torch.testing.assert_close(dx_w, dx_c, atol=0.08, rtol=0)
