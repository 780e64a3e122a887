"""legged_gym's contact choice (an A/B candidate, not the paper's): termination on base
contact only and the ``collision`` cost per leg body touching the terrain."""

import numpy as np
import pytest

from sparsevis.config import compose, to_container
from sparsevis.envs import make_env
from sparsevis.envs import rewards
from sparsevis.envs.factory import default_env_config, validate_env_config
from sparsevis.envs.robot import BODY_NAMES

LEG_BODIES = [b for b in BODY_NAMES if b != "base"]


def test_the_count_is_of_distinct_bodies_touching_the_terrain_through_penalised_geoms():
    # geoms: 0 terrain, 1-2 a thigh (body 5), 3 a shank (body 6), 4 its foot (not penalised), 5 base
    is_terrain = np.array([True, False, False, False, False, False])
    is_penalised = np.array([False, True, True, True, False, False])
    geom_body = np.array([0, 5, 5, 6, 6, 1])
    count = rewards.penalised_contact_count
    assert count(np.zeros((0, 2), int), is_terrain, is_penalised, geom_body) == 0
    assert count([[0, 1], [2, 0]], is_terrain, is_penalised, geom_body) == 1  # two geoms, one body
    assert count([[0, 1], [3, 0]], is_terrain, is_penalised, geom_body) == 2  # either side of the pair
    assert count([[0, 4], [0, 5]], is_terrain, is_penalised, geom_body) == 0  # a foot, the base
    assert count([[1, 3]], is_terrain, is_penalised, geom_body) == 0  # robot-robot, no terrain


def test_the_collision_term_is_legged_gyms_scale_per_body_and_off_in_the_paper():
    assert rewards.collision_reward(3, -1.0) == -3.0  # legged_gym: collision = -1 per body
    assert np.all(rewards.collision_reward(np.array([0, 2]), 0.0) == 0.0)
    reward = default_env_config()["reward"]
    assert reward["c_collision"] == 0.0 and reward["collision_bodies"] == []


def test_the_conf_group_sets_legged_gyms_choice():
    env = to_container(compose("train", ["+contacts=legged_gym"]))["env"]
    assert env["termination"]["contact_bodies"] == ["base"]  # terminate_after_contacts_on = ["base"]
    assert env["reward"]["c_collision"] == -1.0
    assert sorted(env["reward"]["collision_bodies"]) == sorted(LEG_BODIES)  # THIGH, SHANK (+ our HIPs)
    validate_env_config(env)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"c_collision": 1.0}, "c_collision=1.0 must be <= 0"),
        ({"c_collision": -1.0, "collision_bodies": ["LF_FOOT"]}, "collision_bodies=['LF_FOOT']"),
        ({"c_collision": -1.0}, "counts nothing"),
    ],
)
def test_a_bad_collision_config_is_refused_naming_the_value(change, message):
    cfg = default_env_config()
    cfg["reward"] = {**cfg["reward"], **change}
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        validate_env_config(cfg)


def _sinking_robot(termination_bodies, collision_bodies=LEG_BODIES):
    """A robot on flat ground with PD gains too soft to carry it (kp 3): it sinks onto its
    knees (the thighs' knee drives) in about 0.35 s, feet still on the ground."""
    cfg = default_env_config()
    cfg.update(num_envs=1)
    cfg["robot"] = {**cfg["robot"], "kp": 3.0}
    cfg["termination"] = {
        **cfg["termination"],
        "contact_bodies": termination_bodies,
        "min_base_height": 0.01,
        "max_tilt": 3.0,
    }
    cfg["reward"] = {**cfg["reward"], "c_collision": -1.0, "collision_bodies": collision_bodies}
    return make_env(cfg, seed=0)


def test_a_kneeling_robot_pays_per_knee_under_legged_gym_and_falls_under_the_paper():
    env = _sinking_robot(["base"])
    td = env.reset()
    terms = []
    for _ in range(80):
        td = env.step(td.set("action", env.action_spec.zero()))["next"]
        assert not td["done"].any()  # nothing but the base ends an episode
        terms.append(td["reward_terms", "collision"].item())
    env.close()
    assert terms[0] == 0.0  # standing: only the feet touch, and they are never counted
    assert terms[-1] == -4.0  # four knees on the ground
    env = _sinking_robot(default_env_config()["termination"]["contact_bodies"])  # the paper's
    td = env.reset()
    for step in range(80):
        td = env.step(td.set("action", env.action_spec.zero()))["next"]
        if td["terminated"].any():
            break
    causes = env.tasks[0].fall_causes()
    env.close()
    assert td["terminated"].item() and step < 79
    assert all(c.endswith("_THIGH") for c in causes if c.startswith("contact:"))


HIPS = ["LF_HIP", "RF_HIP", "LH_HIP", "RH_HIP"]
THIGHS = ["LF_THIGH", "RF_THIGH", "LH_THIGH", "RH_THIGH"]


def test_the_thighs_option_keeps_base_and_hips_fatal_and_costs_each_thigh():
    env_cfg = to_container(compose("train", ["+contacts=thighs"]))["env"]
    assert env_cfg["termination"]["contact_bodies"] == ["base", *HIPS]
    assert env_cfg["reward"]["c_collision"] == -1.0 and env_cfg["reward"]["collision_bodies"] == THIGHS
    validate_env_config(env_cfg)
    # kneeling on four thighs is a cost of 1 per thigh and step, not a fall
    env = _sinking_robot(env_cfg["termination"]["contact_bodies"], THIGHS)
    td = env.reset()
    for _ in range(80):
        td = env.step(td.set("action", env.action_spec.zero()))["next"]
        assert not td["done"].any()
    assert td["reward_terms", "collision"].item() == -4.0
    env.close()
