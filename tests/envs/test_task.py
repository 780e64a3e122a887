"""The locomotion Task in simulation (Sec. II-B, II-C-2): standing, falling, the
proprioceptive state s_p, the reward terms of Eq. 2-6 and the PD joint control.

Expected values are computed from raw MuJoCo quantities (free-joint qpos/qvel,
``mj_objectVelocity``, ``actuator_force``) and the paper's formulas, not from the Task.
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np
import pytest

from envs_sim_helpers import actions, free_joint, joint_addresses, quat_about, quat_mul, set_state
from sparsevis.envs import rewards
from sparsevis.envs.factory import make_env
from sparsevis.envs.measurement import measure_tasks
from sparsevis.envs.robot import JOINT_NAMES
from sparsevis.envs.task import PROPRIO_DIM, REWARD_TERM_NAMES

PAPER_TABLE_I = {"c_tau": -1e-4, "c_qdot": -1e-4, "c_orient": -0.05, "c_v": 1.0, "c_psi": -5.0, "psi_clip": 0.3}


@pytest.fixture(scope="module")
def env():
    """One sub-environment with a fixed command (vx, vy) = (0.5, 0.1) m/s on flat ground."""
    e = make_env(num_envs=1, seed=0, terrain="flat", vx=0.5, vy=0.1)
    yield e
    e.close()


def _base_id(physics) -> int:
    return mujoco.mj_name2id(physics.model.ptr, mujoco.mjtObj.mjOBJ_BODY, "anymal_b/base")


def _rpy(quat) -> tuple[float, float, float]:
    """Z-Y-X Euler angles of a (w, x, y, z) quaternion, from the textbook formulas."""
    w, x, y, z = quat / np.linalg.norm(quat)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def _zyx(yaw, pitch, roll) -> np.ndarray:
    return quat_mul(quat_mul(quat_about("z", yaw), quat_about("y", pitch)), quat_about("x", roll))


# ------------------------------------------------------------------ standing and falling


def test_nominal_pose_stands_for_five_seconds(env, env_cfg):
    assert env_cfg["episode_length_s"] >= 5.0
    td = env.reset()
    z0 = td["proprio"][0, 0].item()
    assert z0 == pytest.approx(0.50)  # spawn_height
    heights, uprights = [], []
    zero = actions(1, 0.0)
    for _ in range(500):  # 5 s at 100 Hz
        out = env.step(zero)["next"]
        assert not out["done"].any() and not out["terminated"].any()
        heights.append(out["proprio"][0, 0].item())
        uprights.append(out["proprio"][0, 3].item())
    heights = np.asarray(heights)
    assert heights.min() >= 0.40 and heights.max() <= 0.52
    # It settles where conf/env/paper.yaml says (~0.46 m), level, without walking off.
    assert heights[-100:] == pytest.approx(0.46, abs=0.02)
    assert np.ptp(heights[-100:]) < 2e-3
    assert min(uprights) > math.cos(0.05)
    base = out["base_pos"][0].numpy()
    assert np.hypot(base[0], base[1]) < 0.05
    assert base[2] == pytest.approx(heights[-1], abs=1e-6)


def test_robot_dropped_on_its_back_terminates_with_discount_zero(env):
    upside_down = quat_about("x", math.pi)
    env.reset()
    physics = env.composer_envs[0].physics
    set_state(physics, pos=(0.0, 0.0, 0.30), quat=upside_down)
    zero = actions(1, 0.0)
    for k in range(100):  # one second
        out = env.step(zero)["next"]
        if out["done"].any():
            break
    assert out["done"].item(), "no termination within 1 s"
    assert out["terminated"].item() and not out["truncated"].item()

    # composer's own time step for the same situation: LAST with discount 0.
    cenv = env.composer_envs[0]
    cenv.reset()
    set_state(cenv.physics, pos=(0.0, 0.0, 0.30), quat=upside_down)
    for k in range(100):
        ts = cenv.step(np.zeros(12))
        if ts.last():
            break
    assert ts.last() and ts.discount == 0.0
    assert cenv.task.fallen


def test_standing_upright_is_not_a_fall_and_keeps_discount_one(env):
    cenv = env.composer_envs[0]
    cenv.reset()
    for _ in range(20):
        ts = cenv.step(np.zeros(12))
        assert ts.mid() and ts.discount == 1.0


# --------------------------------------------------------------------- proprio layout


def test_proprio_layout_on_a_known_state(env, env_cfg):
    """task.py: d_z, world z in the base frame, yaw error, (v_ref - v) in the heading frame,
    q, base linear and angular velocity in the base frame, qdot."""
    env.reset()
    physics, task = env.composer_envs[0].physics, env.composer_envs[0].task
    assert (task.draw.vx, task.draw.vy, task.draw.yaw_ref) == (0.5, 0.1, 0.0)
    nominal = np.asarray(env_cfg["robot"]["nominal_pose"])
    q = nominal + np.linspace(-0.1, 0.1, 12)
    qdot = np.linspace(0.5, -0.6, 12)
    v_world = np.array([0.3, 0.1, 0.05])
    w_body = np.array([0.1, -0.2, 0.3])
    yaw = 0.2
    pos = (0.1, -0.2, 0.43)
    set_state(physics, pos=pos, quat=quat_about("z", yaw), lin_vel=v_world, ang_vel=w_body, joints=q, joint_vel=qdot)
    proprio, _ = task.observe(physics)
    assert proprio.shape == (PROPRIO_DIM,) == (37,) and proprio.dtype == np.float32
    p = proprio.astype(np.float64)
    tol = dict(abs=1e-6)
    assert p[0] == pytest.approx(0.43, **tol)  # d_z, world
    assert p[1:4] == pytest.approx([0.0, 0.0, 1.0], **tol)  # level: world z = base z
    assert p[4] == pytest.approx(-0.2, **tol)  # psi_ref - psi, psi_ref = 0
    c, s = math.cos(yaw), math.sin(yaw)
    v_heading = np.array([c * v_world[0] + s * v_world[1], -s * v_world[0] + c * v_world[1]])
    assert p[5:7] == pytest.approx(np.array([0.5, 0.1]) - v_heading, **tol)
    assert p[7:19] == pytest.approx(q, **tol)
    # Base-frame velocities of the base frame origin, as MuJoCo itself reports them.
    res = np.zeros(6)
    mujoco.mj_objectVelocity(physics.model.ptr, physics.data.ptr, mujoco.mjtObj.mjOBJ_XBODY, _base_id(physics), res, 1)
    assert p[19:22] == pytest.approx(res[3:], **tol)
    assert p[19:22] == pytest.approx([v_heading[0], v_heading[1], v_world[2]], **tol)  # yaw only
    assert p[22:25] == pytest.approx(res[:3], **tol)
    assert p[22:25] == pytest.approx(w_body, **tol)
    assert p[25:37] == pytest.approx(qdot, **tol)
    # The joint order is robot.JOINT_NAMES, checked by name.
    named = physics.named.data.qpos
    assert [named[f"anymal_b/{n}"][0] for n in JOINT_NAMES] == pytest.approx(p[7:19].tolist(), **tol)


def test_proprio_attitude_terms_are_the_third_row_of_the_rotation(env):
    env.reset()
    physics, task = env.composer_envs[0].physics, env.composer_envs[0].task
    roll, pitch, yaw = 0.05, 0.1, -0.4
    set_state(physics, pos=(0.0, 0.0, 0.45), quat=_zyx(yaw, pitch, roll))
    p = task.observe(physics)[0].astype(np.float64)
    expected = [-math.sin(pitch), math.sin(roll) * math.cos(pitch), math.cos(roll) * math.cos(pitch)]
    assert p[1:4] == pytest.approx(expected, abs=1e-6)
    assert p[4] == pytest.approx(0.4, abs=1e-6)


@pytest.mark.parametrize("yaw, error", [(3.0, -3.0), (-3.0, 3.0), (3.3, 2 * math.pi - 3.3), (-3.3, 3.3 - 2 * math.pi)])
def test_yaw_error_is_wrapped_to_minus_pi_pi(env, yaw, error):
    env.reset()
    physics, task = env.composer_envs[0].physics, env.composer_envs[0].task
    set_state(physics, pos=(0.0, 0.0, 0.45), quat=quat_about("z", yaw))
    assert task.observe(physics)[0][4] == pytest.approx(error, abs=1e-5)
    assert -math.pi <= task.state["yaw_error"] < math.pi


def test_observe_reports_an_externally_set_state(env):
    """task.py: observe() gives '(proprio, rays) of the current state'."""
    env.reset()
    physics, task = env.composer_envs[0].physics, env.composer_envs[0].task
    set_state(physics, pos=(0.0, 0.0, 0.40), new_time=False)
    proprio, rays = task.observe(physics)
    assert rays[0] == pytest.approx(0.40 + 0.05, abs=1e-4)  # the rays see the new height
    assert proprio[0] == pytest.approx(0.40, abs=1e-6)  # so must d_z


# ------------------------------------------------------------------------ reward terms


def test_reward_coefficients_are_table_i(env_cfg):
    for key, value in PAPER_TABLE_I.items():
        assert env_cfg["reward"][key] == value
    assert env_cfg["reward"]["fall_penalty"] == 0.0  # the paper has none
    assert env_cfg["reward"]["c_collision"] == 0.0  # nor a contact cost (legged_gym's, opt-in)
    assert env_cfg["reward"]["c_feet_air_time"] == 0.0  # nor a swing reward (legged_gym's, opt-in)


@pytest.fixture(scope="module")
def env2():
    e = make_env(num_envs=2, seed=4, terrain="flat")
    yield e
    e.close()


def _expected_terms(physics, draw, c) -> dict[str, float]:
    """Eq. 2-6 from raw physics quantities (no use of the Task's state)."""
    d = physics.data
    q0, _ = free_joint(physics)
    quat = np.array(d.qpos[q0 + 3 : q0 + 7])
    roll, pitch, yaw = _rpy(quat)
    vx, vy = d.qvel[0], d.qvel[1]
    v_heading = (math.cos(yaw) * vx + math.sin(yaw) * vy, -math.sin(yaw) * vx + math.cos(yaw) * vy)
    _, jv = joint_addresses(physics)
    tau = np.array(d.actuator_force)
    assert tau.shape == (12,)
    yaw_err = (draw.yaw_ref - yaw + math.pi) % (2 * math.pi) - math.pi
    v_ref = np.array([draw.vx, draw.vy])
    scale = max(np.hypot(*v_ref), c["v_ref_min"])
    return {
        "torque": c["c_tau"] * float(tau @ tau),
        "joint_velocity": c["c_qdot"] * float(d.qvel[jv] @ d.qvel[jv]),
        "orientation": c["c_orient"] * (abs(roll) + abs(pitch)) / math.pi,
        "velocity": 1 - c["c_v"] * float(np.sum(((v_ref - np.array(v_heading)) / scale) ** 2)),
        "heading": c["c_psi"] * min(abs(yaw_err / math.pi), c["psi_clip"]),
        "collision": 0.0,  # the paper's config penalises no contact (c_collision 0, no bodies)
        "feet_air_time": 0.0,  # nor rewards a swing (c_feet_air_time 0)
        "base_height": 0.0,  # nor charges a low base (c_base_height 0)
        "hip_height": 0.0,  # nor low hips (c_hip_height 0)
        "feet_stumble": 0.0,  # nor a foot against a riser face (c_feet_stumble 0)
        "feet_clearance": 0.0,  # nor a foot that travels low (c_feet_clearance 0)
    }


def test_reward_terms_sum_to_the_reward_and_follow_eq_2_to_6(env2, env_cfg):
    c = dict(env_cfg["reward"])
    env2.reset()
    rng = np.random.default_rng(0)
    names = set(REWARD_TERM_NAMES)
    assert names == {
        "torque",
        "joint_velocity",
        "orientation",
        "velocity",
        "heading",
        "collision",
        "feet_air_time",
        "base_height",
        "hip_height",
        "feet_stumble",
        "feet_clearance",
    }
    nonzero = {n: False for n in names}
    for _ in range(40):
        out = env2.step(actions(2, rng.uniform(-0.4, 0.4, (2, 12))))["next"]
        assert not out["done"].any()
        assert set(out["reward_terms"].keys()) == names
        total = sum(out["reward_terms", n] for n in REWARD_TERM_NAMES)
        assert out["reward"].numpy() == pytest.approx(total.numpy(), rel=1e-5, abs=1e-6)
        for i, cenv in enumerate(env2.composer_envs):
            s = cenv.task.state
            pure = {n: fn(s, c) for n, fn in rewards.REWARD_TERMS.items()}
            direct = {
                "torque": rewards.torque_reward(s["torque"], c["c_tau"]),
                "joint_velocity": rewards.joint_velocity_reward(s["qvel"], c["c_qdot"]),
                "orientation": rewards.orientation_reward(s["roll"], s["pitch"], c["c_orient"]),
                "velocity": rewards.velocity_reward(s["v_ref"], s["v_heading"], c["c_v"], c["v_ref_min"]),
                "heading": rewards.heading_reward(s["yaw_error"], c["c_psi"], c["psi_clip"]),
                "collision": rewards.collision_reward(s["collision_count"], c["c_collision"]),
                "feet_air_time": rewards.feet_air_time_reward(
                    s["swing"],
                    s["first_contact"],
                    s["v_ref"],
                    c["c_feet_air_time"],
                    c["feet_air_time_threshold"],
                    c["feet_air_time_min_command"],
                ),
                "base_height": rewards.base_height_reward(
                    s["base_height"], c["c_base_height"], c["base_height_target"]
                ),
                "hip_height": rewards.hip_height_reward(s["hip_height"], c["c_hip_height"], c["hip_height_target"]),
                "feet_stumble": rewards.feet_stumble_reward(s["stumbled"], c["c_feet_stumble"]),
                "feet_clearance": rewards.feet_clearance_reward(
                    s["foot_clearance"], s["foot_speed"], c["c_feet_clearance"], c["feet_clearance_target"]
                ),
            }
            physical = _expected_terms(cenv.physics, cenv.task.draw, c)
            for n in names:
                got = out["reward_terms", n][i, 0].item()
                assert got == pytest.approx(pure[n], rel=1e-5, abs=1e-7), n
                assert pure[n] == direct[n], n
                assert pure[n] == pytest.approx(physical[n], rel=1e-9, abs=1e-12), n
                nonzero[n] |= abs(got) > 1e-9
    # every term of the paper was exercised (the opt-in terms are off in its config:
    # test_contacts.py, test_feet_air_time.py, test_base_height.py)
    opt_in = ("collision", "feet_air_time", "base_height", "hip_height", "feet_stumble", "feet_clearance")
    assert all(v for n, v in nonzero.items() if n not in opt_in), nonzero


def test_fall_penalty_is_added_on_the_falling_step_only(env_cfg):
    cfg = copy.deepcopy(env_cfg)
    cfg["reward"]["fall_penalty"] = -10.0
    env = make_env(cfg, num_envs=1, seed=2)
    try:
        env.reset()
        rewards_, sums = [], []
        for _ in range(100):
            out = env.step(actions(1, 3.0))["next"]  # full joint offsets: the robot collapses
            rewards_.append(out["reward"].item())
            sums.append(sum(out["reward_terms", n].item() for n in REWARD_TERM_NAMES))
            if out["done"].item():
                break
        assert out["terminated"].item(), "the robot did not fall"
        assert rewards_[-1] == pytest.approx(sums[-1] - 10.0, abs=1e-5)
        assert rewards_[:-1] == pytest.approx(sums[:-1], abs=1e-5)
    finally:
        env.close()


# ------------------------------------------------------------------------ PD control


def test_joint_targets_and_pd_torques(env, env_cfg):
    """robot.py: q_des = q_nominal + action_scale * clip(a, +-action_clip), tracked by a PD
    law tau = kp (q_des - q) - kd qdot saturated at the torque limit."""
    r = env_cfg["robot"]
    env.reset()
    physics = env.composer_envs[0].physics
    a = np.linspace(-4.0, 4.0, 12)  # the ends exceed action_clip = 3
    env.step(actions(1, a))
    q_des = np.asarray(r["nominal_pose"]) + r["action_scale"] * np.clip(a, -r["action_clip"], r["action_clip"])
    d = physics.data
    assert np.asarray(d.ctrl) == pytest.approx(q_des, abs=1e-6)
    mujoco.mj_forward(physics.model.ptr, d.ptr)  # forces at the current state
    jq, jv = joint_addresses(physics)
    tau = np.clip(r["kp"] * (q_des - d.qpos[jq]) - r["kd"] * d.qvel[jv], -r["torque_limit"], r["torque_limit"])
    assert np.asarray(d.actuator_force) == pytest.approx(tau, abs=1e-6)
    assert np.abs(tau).max() == pytest.approx(r["torque_limit"])  # the saturation was exercised


# ------------------------------------------------------------------ height above the terrain
@pytest.fixture(scope="module")
def step_env(env_cfg):
    """A 20 cm step whose front edge is at x = 1.5 m."""
    cfg = copy.deepcopy(env_cfg)
    cfg.update(num_envs=1)
    cfg["task"] = {**cfg["task"], "terrain": "step", "vx": [0.5, 0.5], "zero_below": 0.0}
    cfg["terrain"] = {**cfg["terrain"], "start_x": [1.5, 1.5], "step": {"height": [0.2, 0.2], "platform_length": 2.0}}
    e = make_env(cfg, seed=0)
    e.reset()
    yield e
    e.close()


@pytest.mark.parametrize(
    "base_x, base_z, fallen",
    [
        (1.55, 0.46, False),  # base just past the edge, hind hips over the ground: 0.46 m above it
        (1.00, 0.46, False),  # on the ground before the step
        (2.50, 0.66, False),  # standing on the platform: 0.46 m above it
        (2.50, 0.45, True),  # the whole body over the platform, 0.25 m above it: collapsed
        (1.00, 0.25, True),  # on the ground, 0.25 m above it
    ],
)
def test_height_test_looks_at_the_lowest_terrain_under_the_body(step_env, base_x, base_z, fallen):
    """The base's height is measured above the lowest terrain under the base and its hips
    (x +- 0.277 m): passing over a 20 cm step edge is not a fall, sinking onto it is."""
    task, physics = step_env.composer_envs[0].task, step_env.composer_envs[0].physics
    assert task.terrain.height_at(1.55, 0.0) == pytest.approx(0.2)  # the course is what we think
    set_state(physics, (base_x, 0.0, base_z))
    assert task.is_below_min_height(np.array([base_x, 0.0, base_z])) is fallen


@pytest.mark.parametrize(
    "pos, quat, expected",
    [
        ((1.0, 0.0, 0.46), (1.0, 0.0, 0.0, 0.0), ()),  # standing: no fall
        ((1.0, 0.0, 0.25), (1.0, 0.0, 0.0, 0.0), ("height",)),  # sunk 0.25 m above the ground
        (
            (1.0, 0.0, 0.15),
            tuple(quat_about("x", math.pi)),
            ("tilt", "height", "contact:base"),
        ),  # upside down on the floor
    ],
)
def test_fall_causes_name_the_tests_a_state_fails(step_env, pos, quat, expected):
    """The diagnosis of a fall names each failed test: tilt beyond max_tilt, the base below
    min_base_height, and every forbidden body touching the terrain."""
    task, physics = step_env.composer_envs[0].task, step_env.composer_envs[0].physics
    set_state(physics, pos, quat)
    causes = task.fall_causes()
    assert tuple(c for c in causes if not c.startswith("contact:")) == tuple(
        c for c in expected if not c.startswith("contact:")
    )
    assert all(c in causes for c in expected)  # the base on the floor (hips, thighs may touch too)
    # The diagnosis agrees with the fall flag the env ends episodes on.
    assert bool(causes) == measure_tasks([task]).quantities["fallen"][0]
