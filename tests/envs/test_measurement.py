"""measurement.py: the batch measurement is each task measured alone, and measuring changes
nothing (no cache stands between a state and its quantities); task.py takes its typed config."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from envs_sim_helpers import actions
from sparsevis.envs.batched import build_composer_env
from sparsevis.envs.factory import make_env, sampler_from_config
from sparsevis.envs.measurement import measure_tasks
from sparsevis.envs.task import LocomotionTask
from sparsevis.schema import EnvConfig, typed


def _swing_env(env_cfg, n=3):
    cfg = copy.deepcopy(env_cfg)
    cfg["reward"]["c_feet_air_time"] = 2.0  # the swing clock counts: the one piece of reward state
    return make_env(cfg, num_envs=n, seed=4, terrain="stairs", vx=0.6)


def test_a_batch_measurement_is_each_task_measured_alone_and_measuring_changes_nothing(env_cfg):
    env = _swing_env(env_cfg)
    env.reset()
    rng = np.random.default_rng(0)
    touched = False
    for _ in range(30):
        env.step(actions(3, rng.uniform(-0.4, 0.4, (3, 12))))
        tasks = env.tasks
        batch = measure_tasks(tasks)
        touched |= bool(batch.quantities["foot_contact"].any())
        for i, task in enumerate(tasks):
            # Equal up to the rounding of numpy's reductions, which depends on the batch's shape.
            alone = measure_tasks([task])
            np.testing.assert_array_equal(alone.proprio[0], batch.proprio[i])
            for key, value in batch.quantities.items():
                np.testing.assert_allclose(alone.quantities[key][0], value[i], rtol=1e-12, atol=1e-15, err_msg=key)
        again = measure_tasks(tasks)  # the swing clock is read, not advanced
        for key, value in batch.quantities.items():
            np.testing.assert_array_equal(again.quantities[key], value, err_msg=key)
    assert touched  # the swing clock's inputs were exercised
    env.close()


def test_record_step_keeps_the_row_it_is_handed(env_cfg):
    env = _swing_env(env_cfg, n=2)
    env.reset()
    env.step(actions(2, np.zeros((2, 12))))
    task = env.tasks[1]
    row = measure_tasks(env.tasks).row(1)
    task.record_step(row)
    assert task.state is row
    np.testing.assert_array_equal(task.last_reward_terms, row["terms"])
    # The next measurement starts from the clock the row advanced to.
    np.testing.assert_array_equal(task.reading().air_time, row["air_time_next"])
    env.close()


def test_the_task_takes_an_env_config_and_refuses_a_mapping(env_cfg):
    with pytest.raises(TypeError, match="EnvConfig, not a dict.*typed"):
        LocomotionTask(env_cfg, None, None, None, None)
    # The composer env's builder types a validated mapping at its boundary.
    env = build_composer_env(env_cfg, sampler_from_config(typed(EnvConfig, env_cfg, "env").task), seed=0)
    assert env.task.fall_penalty == env_cfg["reward"]["fall_penalty"]
    env.close()
