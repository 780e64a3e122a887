"""Each reward term equals its formula (Eq. 2-6, Table I) on hand-made states."""

import math

import numpy as np
import pytest

from sparsevis.envs import rewards
from sparsevis.envs.factory import default_env_config

PAPER = dict(c_tau=-1e-4, c_qdot=-1e-4, c_orient=-0.05, c_v=1.0, c_psi=-5.0, psi_clip=0.3, v_ref_min=0.15)


def test_torque_term_is_coefficient_times_squared_norm():
    tau = np.full(12, 10.0)  # 10 N m on every joint: ||tau||^2 = 1200
    assert rewards.torque_reward(tau, PAPER["c_tau"]) == pytest.approx(-0.12)


def test_joint_velocity_term():
    qdot = np.array([3.0, 4.0] + [0.0] * 10)  # ||qdot||^2 = 25
    assert rewards.joint_velocity_reward(qdot, PAPER["c_qdot"]) == pytest.approx(-0.0025)


def test_orientation_term_uses_absolute_roll_and_pitch_over_pi():
    assert rewards.orientation_reward(0.1, -0.2, -0.05) == pytest.approx(-0.05 * 0.3 / math.pi)
    assert rewards.orientation_reward(0.0, 0.0, -0.05) == 0.0


def test_velocity_term_is_one_on_perfect_tracking_and_normalised_by_command():
    v_ref = np.array([0.6, 0.0])
    assert rewards.velocity_reward(v_ref, v_ref, 1.0, 0.15) == pytest.approx(1.0)
    # standing still under a moving command: ||(v_ref - 0) / ||v_ref|| ||^2 = 1 -> r_v = 0
    assert rewards.velocity_reward(v_ref, np.zeros(2), 1.0, 0.15) == pytest.approx(0.0)
    # walking backwards at the commanded speed: error 2 ||v_ref|| -> 1 - 4
    assert rewards.velocity_reward(v_ref, -v_ref, 1.0, 0.15) == pytest.approx(-3.0)


def test_velocity_term_at_zero_command_divides_by_v_ref_min():
    v = np.array([0.03, 0.04])  # 0.05 m/s drift
    expected = 1.0 - (0.05 / 0.15) ** 2
    assert rewards.velocity_reward(np.zeros(2), v, 1.0, 0.15) == pytest.approx(expected)
    assert rewards.velocity_reward(np.zeros(2), np.zeros(2), 1.0, 0.15) == 1.0


def test_heading_term_clips_at_psi_clip():
    assert rewards.heading_reward(0.1 * math.pi, -5.0, 0.3) == pytest.approx(-0.5)
    assert rewards.heading_reward(-0.9 * math.pi, -5.0, 0.3) == pytest.approx(-1.5)  # clipped
    # wrapped: 2 pi - 0.1 pi is an error of -0.1 pi
    assert rewards.heading_reward(1.9 * math.pi, -5.0, 0.3) == pytest.approx(-0.5)


def test_reward_table_names_the_five_terms_of_the_paper_and_the_opt_in_terms():
    state = dict(
        torque=np.full(12, 10.0),
        qvel=np.zeros(12),
        roll=0.0,
        pitch=0.0,
        v_ref=np.array([0.5, 0.0]),
        v_heading=np.array([0.5, 0.0]),
        yaw_error=0.0,
        collision_count=2.0,
        swing=np.full(4, 0.2),
        first_contact=np.ones(4, bool),
        base_height=0.30,
        hip_height=np.full(4, 0.30),
        stumbled=1.0,
        foot_clearance=np.full(4, 0.02),
        foot_speed=np.full(4, 1.0),
    )
    reward = default_env_config()["reward"]  # Table I, the opt-in terms at their off values
    assert {k: reward[k] for k in PAPER} == PAPER
    values = {k: f(state, reward) for k, f in rewards.REWARD_TERMS.items()}
    assert set(values) == {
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
    assert sum(values.values()) == pytest.approx(1.0 - 0.12)  # the opt-in terms off: the paper's sum
