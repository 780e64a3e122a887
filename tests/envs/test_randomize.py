"""Domain randomisation (``env.randomize``, not the paper's): each option changes what it
should in the MuJoCo model or state (the feet's and the terrain's friction, the base's mass,
the joints' torque, the fan's ray directions, the base's velocity at a push), and with the
defaults nothing is drawn or written: the paper's rollouts are unchanged."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import torch

from sparsevis.envs import make_env
from sparsevis.envs.factory import default_env_config, validate_env_config
from sparsevis.envs.randomize import mount_rotation


def _cfg(**randomize) -> dict:
    cfg = copy.deepcopy(default_env_config())
    cfg["randomize"].update(randomize)
    return cfg


def _rollout(cfg: dict, steps: int, seed: int = 3) -> list[np.ndarray]:
    env = make_env(cfg, num_envs=2, seed=seed)
    try:
        td = env.reset()
        out = [torch.cat([td["proprio"], td["rays"]], -1).numpy().copy()]
        action = torch.zeros(2, 12)
        for _ in range(steps):
            td = env.step(td.set("action", action))["next"]
            out.append(torch.cat([td["proprio"], td["rays"]], -1).numpy().copy())
    finally:
        env.close()
    return out


def test_the_defaults_randomise_nothing_and_leave_the_paper_rollout_unchanged():
    env = make_env(_cfg(), num_envs=1, seed=0)
    try:
        assert env.tasks[0]._randomizer is None and env.tasks[0]._mount is None
    finally:
        env.close()
    # Drawn after the episode: a run whose only option is a friction scale of exactly 1 has
    # the paper's episodes, observations and physics, bit for bit.
    paper, identity = _rollout(_cfg(), 20), _rollout(_cfg(push_interval_s=100.0, push_velocity=1.0), 20)
    for a, b in zip(paper, identity):
        np.testing.assert_array_equal(a, b)


def test_friction_payload_and_motor_strength_are_drawn_per_episode_into_the_model():
    env = make_env(
        _cfg(friction_scale=[0.5, 0.6], payload_kg=[2.0, 3.0], motor_strength=[0.7, 0.8]), num_envs=1, seed=0
    )
    nominal = make_env(_cfg(), num_envs=1, seed=0)
    try:
        task, m0 = env.tasks[0], nominal.tasks[0].mj_model
        feet = task._contacts.foot_ids
        draws = []
        for _ in range(3):
            env.reset()
            m = task.mj_model
            scale = m.geom_friction[feet, 0] / m0.geom_friction[feet, 0]
            assert np.allclose(scale, scale[0]) and 0.5 <= scale[0] <= 0.6
            ground = task._arena.ground_geoms[0]
            g = int(env.composer_envs[0].physics.bind(ground).element_id)
            assert m.geom_friction[g, 0] / m0.geom_friction[g, 0] == pytest.approx(scale[0])
            payload = m.body_mass[task._base_id] - m0.body_mass[task._base_id]
            assert 2.0 <= payload <= 3.0
            act = task._act_ids
            strength = m.actuator_forcerange[act, 1] / m0.actuator_forcerange[act, 1]
            assert ((0.7 <= strength) & (strength <= 0.8)).all() and len(np.unique(strength)) == 12  # per joint
            np.testing.assert_allclose(m.actuator_gainprm[act, 0], m0.actuator_gainprm[act, 0] * strength)
            np.testing.assert_allclose(m.actuator_biasprm[act, 1:3], m0.actuator_biasprm[act, 1:3] * strength[:, None])
            draws.append((scale[0], payload))
        assert len(set(draws)) == 3  # a new draw every episode
    finally:
        env.close(), nominal.close()


def test_a_weaker_motor_gives_at_most_its_scaled_torque():
    env = make_env(_cfg(motor_strength=[0.5, 0.5]), num_envs=1, seed=0)
    try:
        td = env.reset()
        bound = env.tasks[0].robot._action_clip  # targets 0.9 rad off: 25 N m/rad x 0.9 rad > 20 N m
        env.step(td.set("action", torch.full((1, 12), float(bound))))
        force = env.tasks[0].mj_data.actuator_force[env.tasks[0]._act_ids]
        assert np.abs(force).max() == pytest.approx(20.0)  # half the paper's 40 N m
    finally:
        env.close()


def test_a_pitched_mount_turns_the_rays_down_by_its_angle():
    pitch = 10.0
    env = make_env(_cfg(ray_pitch_deg=[pitch, pitch]), num_envs=1, seed=0)
    try:
        td = env.reset()
        task = env.tasks[0]
        origin, rot = task.ray_pose()
        base = task.mj_data.xmat[task._base_id].reshape(3, 3)
        np.testing.assert_allclose(rot.reshape(3, 3), base @ mount_rotation(math.radians(pitch)))
        # On flat ground each ray ends where its direction meets z = 0: MuJoCo's ray cast agrees.
        dirs = task.fan.directions_body @ rot.reshape(3, 3).T
        down = dirs[:, 2] < -1e-6
        expected = origin[2] / -dirs[down, 2]
        got = task.fan.cast(task.mj_model, task.mj_data, origin, rot)[down]
        np.testing.assert_allclose(got, expected, rtol=1e-6)
        unpitched = task.fan.cast(task.mj_model, task.mj_data, origin, base.reshape(9))
        assert np.abs(got - unpitched[down]).min() > 1e-3  # every ray has moved
        np.testing.assert_allclose(td["rays"][0, down].numpy(), np.minimum(expected, 8.0), rtol=1e-5)
    finally:
        env.close()


def test_a_push_sets_the_base_velocity_at_its_interval_and_not_before():
    dt = default_env_config()["control_dt"]
    pushed = _rollout(_cfg(push_interval_s=3 * dt, push_velocity=1.0), 4)
    plain = _rollout(_cfg(), 4)
    for k in range(4):  # the push comes after control step 3: the observations up to it agree
        np.testing.assert_array_equal(pushed[k], plain[k])
    assert np.abs(pushed[4] - plain[4]).max() > 0.05


@pytest.mark.parametrize(
    "key,value,message",
    [
        ("friction_scale", [1.2, 0.5], r"env\.randomize\.friction_scale=\[1\.2, 0\.5\] must be \[low, high\]"),
        ("friction_scale", [0.0, 1.0], r"friction_scale"),
        ("motor_strength", [0.9], r"motor_strength"),
        ("push_interval_s", 2.0, r"push_interval_s.*push_velocity"),
    ],
)
def test_a_bad_range_is_refused_naming_it(key, value, message):
    cfg = _cfg(**{key: value})
    with pytest.raises(ValueError, match=message):
        validate_env_config(cfg)


def test_the_warp_backend_refuses_randomisation():
    cfg = _cfg(payload_kg=[0.0, 1.0])
    cfg["backend"] = "warp"
    with pytest.raises(ValueError, match=r"env\.randomize .*not implemented on env\.backend=warp"):
        validate_env_config(cfg)
