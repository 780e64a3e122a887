"""The public constructors built without a config (the robot, the ray fan, the default task
sampler, the Task) hold their arguments to the env schema's rules, as the config path does:
the same bad value is refused naming the key, the value and what is allowed."""

import dataclasses
import math

import numpy as np
import pytest

from sparsevis.envs.factory import default_env_config, validate_env_config
from sparsevis.envs.robot import AnymalB
from sparsevis.envs.sensors import RayFan, fan_angles
from sparsevis.envs.task import LocomotionTask
from sparsevis.envs.task_spec import FixedTerrainSampler
from sparsevis.schema import ConfigError, EnvConfig, TerminationConfig, typed

POSE = [0.0] * 12


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"kp": 0.0}, "robot.kp=0.0 must be > 0"),
        ({"kd": -0.2}, "robot.kd=-0.2 must be > 0"),
        ({"torque_limit": 0}, "robot.torque_limit=0 must be > 0"),
        ({"action_scale": -1.0}, "robot.action_scale=-1.0 must be > 0"),
        ({"action_clip": 0.0}, "robot.action_clip=0.0 must be > 0"),
        ({"foot_condim": 2}, "robot.foot_condim=2 must be one of [1, 3, 4, 6]"),
        ({"source": "urdf"}, "robot.source='urdf' must be one of ['bundled', 'menagerie']"),
        ({"nominal_pose": [0.0] * 11}, f"robot.nominal_pose={[0.0] * 11!r} must be a list of 12 numbers"),
    ],
)
def test_the_robot_refuses_an_argument_outside_its_schema_field(kwargs, message):
    with pytest.raises(ConfigError) as err:
        AnymalB(**{"nominal_pose": POSE, **kwargs})
    assert str(err.value) == message


def test_the_robot_takes_a_pose_array_and_the_default_arguments():
    assert len(AnymalB(nominal_pose=np.zeros(12)).actuators) == 12


def test_the_fan_refuses_too_few_rays_a_bad_field_of_view_and_a_bad_range():
    with pytest.raises(ConfigError, match=r"^sensor\.n_rays=1 must be an integer >= 2$"):
        fan_angles(1, 1.0)
    with pytest.raises(ValueError, match=r"^fov=2\.0 rad must lie in \(0, pi/2\)"):
        fan_angles(11, 2.0)
    with pytest.raises(ConfigError, match=r"^sensor\.max_distance=0\.0 must be > 0$"):
        RayFan(11, math.radians(60), max_distance=0.0)
    with pytest.raises(ValueError, match=r"^terrain_group=6 must be a MuJoCo geom group 0\.\.5$"):
        RayFan(11, math.radians(60), terrain_group=6)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"vx": (0.7, 0.0)}, "task.vx=[0.7, 0.0] must be a number or a [low, high] pair with low <= high"),
        ({"vy": (0.3, -0.3)}, "task.vy=[0.3, -0.3] must be a number or a [low, high] pair with low <= high"),
        ({"zero_below": -0.1}, "task.zero_below=-0.1 must be >= 0 m/s"),
    ],
)
def test_the_default_sampler_refuses_what_env_task_refuses(kwargs, message):
    with pytest.raises(ConfigError) as err:
        FixedTerrainSampler("flat", **kwargs)
    assert str(err.value) == message


def test_env_task_zero_below_is_held_to_its_rule_on_the_config_path():
    cfg = default_env_config()
    cfg["task"] = {**cfg["task"], "zero_below": -0.1}
    with pytest.raises(ConfigError, match=r"^env\.task\.zero_below=-0\.1 must be >= 0 m/s$"):
        validate_env_config(cfg)


def test_the_task_refuses_a_contact_list_naming_no_body_of_the_robot_in_a_hand_edited_config():
    cfg = typed(EnvConfig, default_env_config(), "env")
    bad = dataclasses.replace(cfg, termination=TerminationConfig(0.2, 1.0, ["base", "LF_FOOT"]))
    with pytest.raises(
        ConfigError, match=r"^env\.termination\.contact_bodies=\['base', 'LF_FOOT'\] names \['LF_FOOT'\]"
    ):
        LocomotionTask(bad, None, None, None, None)
    bad = dataclasses.replace(cfg, reward=dataclasses.replace(cfg.reward, collision_bodies=["tail"]))
    with pytest.raises(ConfigError, match=r"^env\.reward\.collision_bodies=\['tail'\] names \['tail'\], not bodies"):
        LocomotionTask(bad, None, None, None, None)
