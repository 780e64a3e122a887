"""The Gymnasium API: ``gymnasium.make`` passes ``check_env`` and is the TorchRL env behind
its sensor pipeline; ``make_vec`` steps a batch with Gymnasium 1.x autoreset."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import sparsevis

from _extras import need

gymnasium = need("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402

from sparsevis.gym_env import AnymalBEnv, AnymalBVectorEnv, make_torchrl_env  # noqa: E402

ID = sparsevis.GYM_ENV_ID
STEPS = 5  # episode_length_s=0.05: the time limit truncates after 5 control steps


def actions(n, steps, seed=0):
    return np.random.default_rng(seed).uniform(-0.3, 0.3, (steps, n, 12)).astype(np.float32)


def test_make_passes_the_env_checker():
    env = gymnasium.make(ID, terrain="stairs", vx=0.6)
    check_env(env.unwrapped)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs) and set(obs) == {"proprio", "rays"}
    assert obs["proprio"].shape == (37,) and obs["rays"].shape == (11,)
    assert env.observation_space["rays"].low.min() == 0.1 and env.observation_space["rays"].high.max() == 8.0
    assert env.action_space.shape == (12,) and info["command"][0] == pytest.approx(0.6)
    env.close()


def test_single_env_is_the_torchrl_env_behind_the_sensor_pipeline():
    kw = dict(terrain="step", vx=0.5, transforms={"ablation": {"rays": [1, 2]}})
    env = gymnasium.make(ID, **kw)
    ref = make_torchrl_env(1, **kw)
    obs, _ = env.reset(seed=5)
    ref.set_seed(5)
    td = ref.reset()
    np.testing.assert_array_equal(obs["rays"][:2], np.float32(0.1))  # ablated rays hold the sensor's minimum
    for a in actions(1, 20)[:, 0]:
        obs, reward, terminated, truncated, info = env.step(a)
        td = ref.step(td.set("action", torch.from_numpy(a)[None]))["next"]
        np.testing.assert_array_equal(obs["proprio"], td["proprio"][0].numpy())
        np.testing.assert_array_equal(obs["rays"], td["rays"][0].numpy())
        assert reward == pytest.approx(float(td["reward"][0, 0]))
        assert (terminated, truncated) == (bool(td["terminated"][0, 0]), bool(td["truncated"][0, 0]))
    env.close()


def test_sensor_noise_is_seeded_by_reset_and_stays_in_range():
    def first_rays(seed):
        env = gymnasium.make(ID, transforms={"noise": {"std": 0.05}})
        obs, _ = env.reset(seed=seed)
        return env.step(np.zeros(12, np.float32))[0]["rays"]

    a, b, c = first_rays(1), first_rays(1), first_rays(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c) and a.min() >= 0.1 and a.max() <= 8.0


def test_flattened_observation_is_the_exported_policy_layout():
    env = gymnasium.wrappers.FlattenObservation(gymnasium.make(ID))
    flat, _ = env.reset(seed=0)
    obs = env.unwrapped._robots.obs(env.unwrapped._td)
    np.testing.assert_array_equal(flat, np.concatenate([obs["proprio"][0], obs["rays"][0]]))


def test_vector_env_next_step_autoreset():
    envs = gymnasium.make_vec(ID, num_envs=3, episode_length_s=0.05)
    assert isinstance(envs.unwrapped, gymnasium.vector.VectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = envs.reset(seed=0)
    assert envs.observation_space.contains(obs) and obs["rays"].shape == (3, 11)
    start = obs["proprio"][:, 0].copy()  # base height at the spawn
    for t, a in enumerate(actions(3, STEPS + 2)):
        obs, reward, terminated, truncated, info = envs.step(a)
        assert envs.observation_space.contains(obs) and reward.shape == (3,)
        assert not terminated.any()
        assert truncated.all() == (t == STEPS - 1)
        if t == STEPS:  # the step after the last: a new episode, its action ignored
            np.testing.assert_array_equal(obs["proprio"][:, 0], start)
            assert (reward == 0).all() and not truncated.any()
    envs.close()


def test_vector_env_same_step_autoreset_and_episode_statistics():
    stepped, first = {}, {}
    for mode in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        envs = gymnasium.make_vec(ID, num_envs=2, episode_length_s=0.05, autoreset_mode=mode)
        if mode == AutoresetMode.NEXT_STEP:  # gymnasium's own vector wrappers work on it
            envs = gymnasium.wrappers.vector.RecordEpisodeStatistics(envs)
        first[mode] = envs.reset(seed=0)[0]
        stepped[mode] = [envs.step(a) for a in actions(2, STEPS)]
    last_next, last_same = stepped[AutoresetMode.NEXT_STEP][-1], stepped[AutoresetMode.SAME_STEP][-1]
    assert last_next[3].all() and last_same[3].all()
    assert (last_next[4]["episode"]["l"] == STEPS).all() and last_next[4]["_episode"].all()
    info = last_same[4]
    assert info["_final_obs"].all()
    for i in range(2):  # SAME_STEP: the last observation in info, the first one returned
        np.testing.assert_array_equal(info["final_obs"][i]["proprio"], last_next[0]["proprio"][i])
    state = np.r_[0:5, 7:37]  # the spawn state; the velocity errors follow the new episode's command
    np.testing.assert_array_equal(
        last_same[0]["proprio"][:, state], first[AutoresetMode.SAME_STEP]["proprio"][:, state]
    )


def test_bad_autoreset_mode_is_refused():
    with pytest.raises(
        ValueError, match=r"AnymalBVectorEnv\.autoreset_mode='Disabled' must be one of \['NextStep', 'SameStep'\]"
    ):
        gymnasium.make_vec(ID, num_envs=2, autoreset_mode=AutoresetMode.DISABLED)


@pytest.mark.parametrize("cls", [AnymalBEnv, AnymalBVectorEnv])
def test_a_render_mode_is_refused(cls):
    with pytest.raises(ValueError, match=rf"{cls.__name__}\.render_mode='rgb_array' must be one of \[None\]"):
        cls(render_mode="rgb_array")


def test_a_wrong_action_is_refused_naming_the_shape_it_needs():
    env = gymnasium.make(ID, episode_length_s=0.05)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action of shape \(11,\); expected \(12,\)"):
        env.step(np.zeros(11, np.float32))
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(np.full(12, np.nan, np.float32))
    with pytest.raises(ValueError, match="is not numbers"):
        env.step(["left"] * 12)
    env.step(np.zeros(12, np.float32))  # the env is still usable
    env.close()
    envs = gymnasium.make_vec(ID, num_envs=3, episode_length_s=0.05)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"action of shape \(12,\); expected \(3, 12\)"):
        envs.step(np.zeros(12, np.float32))
    envs.close()
