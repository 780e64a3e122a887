"""legged_gym's swing reward (an A/B candidate, not the paper's): each foot's air time at
touchdown against a 0.5 s threshold, for moving commands only."""

import math

import numpy as np
import pytest

from sparsevis.config import compose, to_container
from sparsevis.envs import make_env, rewards
from sparsevis.envs.factory import default_env_config, upgrade_env_config, validate_env_config

DT = 0.01


def _clock(contacts, dt=DT):
    """Runs the swing clock of one foot over a contact sequence; (first_contact, swing) per step."""
    air, last, out = np.zeros(1), np.zeros(1, bool), []
    for c in contacts:
        first, swing, air = rewards.feet_air_time_step(air, last, np.array([c]), dt)
        last = np.array([c])
        out.append((bool(first[0]), float(swing[0])))
    return out


def test_a_touchdown_is_the_first_filtered_contact_after_a_swing_and_counts_its_own_step():
    steps = _clock([True, False, False, False, True, True, False, True])
    firsts = [k for k, (first, _) in enumerate(steps) if first]
    # step 1 is in the air but still "in contact" through the two-step filter: the clock
    # starts at step 2, so the touchdown at step 4 ends a swing of steps 2, 3 and 4
    assert firsts == [4]
    assert steps[4][1] == pytest.approx(3 * DT)
    # the one-step lift at step 6 is filtered out (the foot touched a step ago): no touchdown
    assert not steps[7][0]


def test_the_reward_is_swing_minus_threshold_per_touching_down_foot_for_moving_commands():
    swing = np.array([[0.6, 0.3, 0.9, 0.2]])
    first = np.array([[True, True, False, False]])
    term = rewards.feet_air_time_reward(swing, first, np.array([[0.5, 0.0]]), 2.0, 0.5, 0.1)
    assert term == pytest.approx([2.0 * ((0.6 - 0.5) + (0.3 - 0.5))])  # the airborne feet do not count
    assert rewards.feet_air_time_reward(swing, first, np.array([[0.05, 0.05]]), 2.0, 0.5, 0.1) == 0.0
    assert rewards.feet_air_time_reward(swing, first, np.array([[0.5, 0.0]]), 0.0, 0.5, 0.1) == 0.0


def test_the_term_is_off_in_the_paper_and_the_conf_group_sets_legged_gyms_choice():
    reward = default_env_config()["reward"]
    assert reward["c_feet_air_time"] == 0.0
    env = to_container(compose("train", ["+feet_air_time=legged_gym"]))["env"]
    # legged_gym: feet_air_time = 1.0 at 50 Hz, threshold 0.5 s, |command| > 0.1 m/s; 2.0 at 100 Hz
    assert env["reward"]["c_feet_air_time"] == 2.0 == pytest.approx(1.0 * 0.02 / env["control_dt"])
    assert env["reward"]["feet_air_time_threshold"] == 0.5
    assert env["reward"]["feet_air_time_min_command"] == 0.1
    validate_env_config(env)
    old = default_env_config()
    for key in ("c_feet_air_time", "feet_air_time_threshold", "feet_air_time_min_command"):
        del old["reward"][key]
    assert upgrade_env_config(old)["reward"]["c_feet_air_time"] == 0.0  # a saved policy keeps its reward


@pytest.mark.parametrize(
    "change, message",
    [
        ({"c_feet_air_time": -1.0}, "c_feet_air_time=-1.0 must be >= 0"),
        ({"feet_air_time_threshold": 0.0}, "feet_air_time_threshold=0.0 must be > 0 s"),
        ({"feet_air_time_min_command": -0.1}, "feet_air_time_min_command=-0.1 must be >= 0"),
    ],
)
def test_a_bad_swing_config_is_refused_naming_the_value(change, message):
    cfg = default_env_config()
    cfg["reward"] = {**cfg["reward"], **change}
    with pytest.raises(ValueError, match=message):
        validate_env_config(cfg)


def test_a_dropped_robot_pays_for_its_short_fall_at_touchdown_only():
    """Spawned with its feet 10 cm above flat ground and a moving command, the robot falls
    freely for sqrt(2 h / g) = 0.14 s: at touchdown every foot ends a 'swing' of that length,
    0.36 s below the threshold, and standing after it earns nothing (from 20 cm it bounces)."""
    drop = 0.10
    cfg = default_env_config()
    cfg["reward"] = {**cfg["reward"], "c_feet_air_time": 2.0}
    probe = make_env(cfg, num_envs=1, seed=0, terrain="flat", vx=0.5)
    probe.reset()
    task = probe.tasks[0]
    foot_z = min(float(task._d.geom_xpos[g, 2]) for g in np.flatnonzero(task._foot_slot >= 0))
    probe.close()
    radius = 0.031  # the foot spheres (assets/anymal_b.xml)
    cfg["spawn_height"] = cfg["spawn_height"] - (foot_z - radius) + drop
    env = make_env(cfg, num_envs=1, seed=0, terrain="flat", vx=0.5)
    td = env.reset()
    terms = []
    for _ in range(150):
        td = env.step(td.set("action", env.action_spec.zero()))["next"]
        terms.append(td["reward_terms", "feet_air_time"].item())
    env.close()
    touchdowns = [k for k, t in enumerate(terms) if t != 0.0]
    fall_s = math.sqrt(2 * drop / 9.81)
    assert touchdowns and (touchdowns[0] + 1) * DT == pytest.approx(fall_s, abs=2 * DT)
    per_foot = 2.0 * (fall_s - 0.5)
    # the four feet land within a step or two of each other
    assert sum(terms[: touchdowns[0] + 3]) == pytest.approx(4 * per_foot, abs=4 * 2.0 * 2 * DT)
    assert all(t == 0.0 for t in terms[touchdowns[0] + 10 :])  # standing: no feet leave the ground
