"""The Warp backend against the composer/CPU env, step by step from the same state.

Before every control step the Warp worlds get the CPU sub-envs' state (qpos, qvel and the
solver's warm start), both take the same action, and the next TensorDicts are compared. On a
step and stairs the robot is first dropped onto the course (the same teleport in both), so
feet, shanks and, with large actions, the base meet the boxes and the robot falls.

Tolerances, and why: MJWarp computes in float32 and stops its solver on its own tolerance and
iteration count, MuJoCo in float64; a control step is 4 physics steps of an elliptic-cone
contact solve. Largest differences in one control step measured on these seeds (Warp 1.20.1
CPU, mujoco-warp 4.0.0 against mujoco 4.0.1; ``pytest -s`` prints them):

===============================  ====  =============  ======  ============  ==========
quantity                         flat  step +-0.5     stairs  stairs +-1    stairs +-3
                                 +-.5                 +-0.5   (opt-in)      (falls)
===============================  ====  =============  ======  ============  ==========
pose (proprio 0-4, 7-18; m, rad) 3e-7  5e-5           5e-7    1.4e-6        1.5e-4
velocities (5-6, 19-36)          5e-5  4e-3           7e-5    2.4e-4        1.1e-2
rays (m)                         3e-7  2e-6           2e-6    3.5e-5        3e-6
reward                           4e-7  7e-6           1e-6    7e-5          8e-5
===============================  ====  =============  ======  ============  ==========

The tests allow 3-5x that (the constants below). Falls, successes, truncations, the collision
count and the swing clock agree exactly. Rare single steps differ more: a robot thrown off the
stairs at +-1.5 lost all its contacts with 1.2e-2 rad between the backends in one step (contact
release at speed: the two solvers' impulses differ), which is why the runs here use +-1.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from _extras import need

need("mujoco_warp")
from sparsevis.envs.sensors import flat_ground_distances  # noqa: E402
from sparsevis.envs.task import REWARD_TERM_NAMES  # noqa: E402

from warp_helpers import cpu_state, pair  # noqa: E402

pytestmark = pytest.mark.slow

POSE = np.r_[0:5, 7:19]  # proprio: height, gravity, yaw error, joint angles
VEL = np.r_[5:7, 19:37]  # proprio: velocity errors, base and joint velocities
POSE_ATOL = 5e-4  # m, rad (and base_pos): a velocity difference times the control step
VEL_ATOL, VEL_RTOL = 6e-2, 1e-2  # m/s, rad/s
RAY_ATOL = 1e-4  # m: a ray's error is the pose's, amplified where it grazes a riser
# terms of velocities and torques inherit the velocities' tolerance; the others the pose's
TERM_TOL = {
    "torque": (1e-2, 1e-2),
    "joint_velocity": (1e-2, 1e-2),
    "velocity": (1e-2, 1e-2),
    "feet_air_time": (1e-2, 1e-2),
    "orientation": (1e-5, 1e-4),
    "heading": (1e-4, 1e-4),
    "collision": (0.0, 0.0),
    "base_height": (0.0, 0.0),  # 0: refused on Warp (c_base_height must be 0 there)
    "hip_height": (0.0, 0.0),  # 0: refused on Warp (c_hip_height must be 0 there)
    "feet_stumble": (0.0, 0.0),  # 0: refused on Warp (c_feet_stumble must be 0 there)
    "feet_clearance": (0.0, 0.0),  # 0: refused on Warp (c_feet_clearance must be 0 there)
}
REWARD_ATOL, REWARD_RTOL = 2e-2, 1e-2
#: the largest differences seen, per quantity (printed with ``pytest -s``)
WORST: dict[str, float] = {}


def _worst(name, a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    fin = np.isfinite(a) & np.isfinite(b)
    if fin.any():
        WORST[name] = max(WORST.get(name, 0.0), float(np.abs(a[fin] - b[fin]).max()))


def _drop_onto_course(cpu, x_offsets):
    """Put sub-env i's base above x = start_x + x_offsets[i] on its terrain, 0.5 m above the
    highest surface under the robot (no leg starts inside a stair); forward the CPU physics
    (as a step would leave it)."""
    for env, dx in zip(cpu.composer_envs, x_offsets):
        task, d, m = env.task, env.physics.data.ptr, env.physics.model.ptr
        x = task.terrain.start_x + dx
        d.qpos[0], d.qpos[2] = x, float(task.terrain.height_at(np.linspace(x - 0.6, x + 0.6, 49)).max()) + 0.5
        mujoco.mj_forward(m, d)


def _compare(nc, nw):
    pc, pw = nc["proprio"].numpy(), nw["proprio"].numpy()
    _worst("proprio_pose", pw[:, POSE], pc[:, POSE])
    _worst("proprio_vel", pw[:, VEL], pc[:, VEL])
    _worst("rays", nw["rays"], nc["rays"])
    _worst("reward", nw["reward"], nc["reward"])
    for t in REWARD_TERM_NAMES:
        _worst(t, nw["reward_terms", t], nc["reward_terms", t])
    np.testing.assert_allclose(pw[:, POSE], pc[:, POSE], atol=POSE_ATOL, rtol=0)
    np.testing.assert_allclose(pw[:, VEL], pc[:, VEL], atol=VEL_ATOL, rtol=VEL_RTOL)
    np.testing.assert_allclose(nw["base_pos"].numpy(), nc["base_pos"].numpy(), atol=POSE_ATOL, rtol=0)
    np.testing.assert_allclose(nw["rays"].numpy(), nc["rays"].numpy(), atol=RAY_ATOL, rtol=0)
    for t in REWARD_TERM_NAMES:
        atol, rtol = TERM_TOL[t]
        np.testing.assert_allclose(
            nw["reward_terms", t].numpy(), nc["reward_terms", t].numpy(), atol=atol, rtol=rtol, err_msg=t
        )
    np.testing.assert_allclose(nw["reward"].numpy(), nc["reward"].numpy(), atol=REWARD_ATOL, rtol=REWARD_RTOL)
    for key in ("terminated", "truncated", "done", "success", "diverged"):
        assert torch.equal(nw[key], nc[key]), key


def _step_both(cpu, wenv, tc, tw, action):
    """One control step of both envs from the CPU env's state with one action; their
    outputs compared. Returns (CPU output, next CPU input, next Warp input)."""
    wenv.set_state(*cpu_state(cpu))
    tc.set("action", action)
    tw.set("action", action.clone())
    oc, tc = cpu.step_and_maybe_reset(tc)
    ow, tw = wenv.step_and_maybe_reset(tw)
    _compare(oc["next"], ow["next"])
    return oc, tc, tw


def _run(terrain, amplitude, steps, x_offsets=None, seed=3, **env):
    WORST.clear()
    cpu, wenv = pair(terrain, len(x_offsets or (0, 0)), seed=seed, **env)
    tc, tw = cpu.reset(), wenv.reset()
    for key in ("terrain", "command", "goal_x", "level", "levels", "obstacle_height"):
        torch.testing.assert_close(tw["task", key], tc["task", key], equal_nan=True, msg=key)
    np.testing.assert_allclose(tw["proprio"].numpy(), tc["proprio"].numpy(), atol=POSE_ATOL)
    np.testing.assert_allclose(tw["rays"].numpy(), tc["rays"].numpy(), atol=RAY_ATOL)
    if x_offsets is not None:
        _drop_onto_course(cpu, x_offsets)
    rng = np.random.default_rng(0)
    falls, nonzero = 0, set()
    for _ in range(steps):
        action = torch.as_tensor(rng.uniform(-amplitude, amplitude, (len(tc), 12)), dtype=torch.float32)
        oc, tc, tw = _step_both(cpu, wenv, tc, tw, action)
        falls += int(oc["next", "terminated"].sum())
        nonzero |= {t for t in REWARD_TERM_NAMES if oc["next", "reward_terms", t].abs().sum() > 0}
    cpu.close()
    wenv.close()
    print(f"\n{terrain} +-{amplitude}: largest differences", {k: f"{v:.1e}" for k, v in WORST.items()})
    return falls, nonzero


def test_flat_ground_equals_cpu():
    _run("flat", 0.5, 25)


@pytest.mark.parametrize("terrain", ["step", "stairs"])
def test_obstacles_equal_cpu(terrain):
    # one robot dropped just before the first edge, one onto the course's middle
    _run(terrain, 0.5, 25, x_offsets=(-0.35, 0.6))


def test_falls_equal_cpu():
    """Large actions on stairs: the robot falls (a fatal contact or tilt), both envs agree on
    the step, and the auto-reset starts the same next episode."""
    falls, _ = _run("stairs", 3.0, 60, x_offsets=(0.3, 0.9))
    assert falls >= 1


def test_opt_in_terms_equal_cpu():
    """legged_gym's collision and feet_air_time terms (contact counts from MJWarp's list)."""
    from sparsevis.envs.factory import default_env_config

    reward = {
        **default_env_config()["reward"],
        "c_collision": -1.0,
        "c_feet_air_time": 2.0,
        "collision_bodies": [
            "LF_THIGH",
            "RF_THIGH",
            "LH_THIGH",
            "RH_THIGH",
            "LF_SHANK",
            "RF_SHANK",
            "LH_SHANK",
            "RH_SHANK",
        ],
    }
    _, nonzero = _run("stairs", 1.0, 40, x_offsets=(0.0, 0.6), reward=reward)
    assert {"collision", "feet_air_time"} <= nonzero


def test_flat_ground_rays_are_analytic():
    """A level base at height h: ray k reads (h + sensor z) / cos(theta_k) (float32)."""
    cpu, wenv = pair("flat", 2)
    cpu.close()
    wenv.reset()
    q, v = wenv._v["qpos"].clone().numpy(), np.zeros(tuple(wenv._v["qvel"].shape))
    heights = np.array([0.45, 0.6])
    q[:, 2], q[:, 3:7] = heights, (1.0, 0.0, 0.0, 0.0)
    wenv.set_state(q, v)
    rot = torch.eye(3).expand(2, 3, 3)
    site = wenv._v["site_xpos"][:, wenv._site_id]
    rays = wenv._cast_rays(site, rot).numpy()
    fan = wenv._task._fan
    sensor_z = np.asarray(wenv.config.sensor.position)[2]
    for i, h in enumerate(heights):
        np.testing.assert_allclose(rays[i], flat_ground_distances(h + sensor_z, fan.angles), rtol=2e-7, atol=1e-6)
    wenv.close()


def test_specs():
    from torchrl.envs.utils import check_env_specs

    cpu, wenv = pair("stairs", 2)
    check_env_specs(wenv)
    assert wenv.observation_spec == cpu.observation_spec
    assert wenv.action_spec == cpu.action_spec and wenv.reward_spec == cpu.reward_spec
    assert wenv.full_done_spec == cpu.full_done_spec
    cpu.close()
    wenv.close()


@pytest.mark.parametrize("rule", ["progress", "legged_gym"])
def test_terrain_levels_and_resets_equal_cpu(rule):
    """Short episodes (0.15 s) with terrain levels on steps: every auto-reset draws the same
    next episode (terrain, command, level, levels, obstacle height) in both backends."""
    levels = {"rule": rule, "n_levels": 10, "params": {"step": {"height": [0.02, 0.20]}}}
    levels.update({"max_init_level": 5} if rule == "legged_gym" else {"start_level": 3, "promote_distance": 0.01})
    WORST.clear()
    cpu, wenv = pair("step", 3, episode_length_s=0.15, terrain_levels=levels)
    tc, tw = cpu.reset(), wenv.reset()
    rng = np.random.default_rng(1)
    resets = 0
    for _ in range(50):
        action = torch.as_tensor(rng.uniform(-0.5, 0.5, (3, 12)), dtype=torch.float32)
        oc, tc, tw = _step_both(cpu, wenv, tc, tw, action)
        resets += int(oc["next", "done"].sum())
        for key in ("terrain", "command", "goal_x", "level", "levels", "obstacle_height"):
            torch.testing.assert_close(tw["task", key], tc["task", key], equal_nan=True, msg=key)
    assert resets >= 9
    cpu.close()
    wenv.close()


def test_partial_reset_leaves_other_worlds_alone():
    """A reset of world 0 alone starts its next episode as the CPU env's, and world 1 keeps
    its state and observation bit for bit (the repeated kinematics pass is idempotent)."""
    from tensordict import TensorDict

    cpu, wenv = pair("step", 2)
    tc, tw = cpu.reset(), wenv.reset()
    rng = np.random.default_rng(2)
    for _ in range(5):
        action = torch.as_tensor(rng.uniform(-0.5, 0.5, (2, 12)), dtype=torch.float32)
        wenv.set_state(*cpu_state(cpu))
        tc.set("action", action)
        tw.set("action", action.clone())
        oc, tc = cpu.step_and_maybe_reset(tc)
        ow, tw = wenv.step_and_maybe_reset(tw)
    qpos, qvel = wenv._v["qpos"].clone(), wenv._v["qvel"].clone()
    before = ow["next"].clone()
    mask = TensorDict({"_reset": torch.tensor([[True], [False]])}, batch_size=[2])
    rc, rw = cpu.reset(mask.clone()), wenv.reset(mask.clone())
    assert torch.equal(wenv._v["qpos"][1], qpos[1]) and torch.equal(wenv._v["qvel"][1], qvel[1])
    # (TorchRL's reset returns zeros in the rows it did not reset: look at the env's buffers)
    for key in ("proprio", "rays", "base_pos"):
        assert torch.equal(wenv._out[key][1], before[key][1]), key
    np.testing.assert_allclose(rw["proprio"][0].numpy(), rc["proprio"][0].numpy(), atol=POSE_ATOL)
    np.testing.assert_allclose(rw["rays"][0].numpy(), rc["rays"][0].numpy(), atol=RAY_ATOL)
    for key in ("terrain", "command", "goal_x", "obstacle_height"):
        torch.testing.assert_close(rw["task", key][0], rc["task", key][0], equal_nan=True, msg=key)
    assert not torch.equal(rw["task", "obstacle_height"][0], before["task", "obstacle_height"][0])
    # and the next step of both worlds, from the same states, is the CPU env's
    action = torch.as_tensor(rng.uniform(-0.5, 0.5, (2, 12)), dtype=torch.float32)
    wenv.set_state(*cpu_state(cpu))
    _compare(cpu.step(tc.set("action", action))["next"], wenv.step(tw.set("action", action.clone()))["next"])
    cpu.close()
    wenv.close()
