"""The bench's physics on visited states is the env's own physics: re-stepping a recorded
state with raw mj_step lands exactly on the state the env reached."""

from __future__ import annotations

import numpy as np
import torch

from sparsevis.bench.visited import VisitedStates
from sparsevis.envs.factory import make_env


def test_restepping_a_recorded_state_reproduces_the_env_step_exactly():
    env = make_env(num_envs=2, seed=3, terrain="stairs", vx=0.5, episode_length_s=0.15)
    try:
        td = env.reset()
        visited = VisitedStates(env)
        rng = np.random.default_rng(0)
        for _ in range(40):  # 15-step episodes: resets with new stairs; large random actions
            td.set("action", torch.as_tensor(rng.uniform(-1, 1, (2, 12)), dtype=torch.float32))
            _, td = env.step_and_maybe_reset(td)
        visited.detach()
        n_sub = int(round(env.config.control_dt / env.config.physics_dt))
        seconds, ends = visited.restep(n_sub)
    finally:
        env.close()
    assert seconds > 0 and len(visited.records) == 80
    nq = visited.models[0].nq
    # Record k (robot k % 2) is followed by record k + 2 of the same robot; where both belong
    # to one episode (same model snapshot), the re-stepped end state is the next record's.
    matched = 0
    for k in range(len(visited.records) - 2):
        model_a, _, _ = visited.records[k]
        model_b, state_b, _ = visited.records[k + 2]
        if model_a != model_b:
            continue
        qpos = state_b[1 : 1 + nq]  # mjSTATE_INTEGRATION starts with time, then qpos, qvel
        qvel = state_b[1 + nq : 1 + nq + visited.models[0].nv]
        np.testing.assert_array_equal(ends[k, :nq], qpos)
        np.testing.assert_array_equal(ends[k, nq:], qvel)
        matched += 1
    assert matched >= 60
    # A new episode (reset) snapshots its own model: the terrain differs between episodes.
    assert len(visited.models) > 2


def test_options_change_the_physics_they_should():
    env = make_env(num_envs=1, seed=0, terrain="flat", vx=0.5)
    try:
        td = env.reset()
        visited = VisitedStates(env)
        for _ in range(10):
            td.set("action", torch.zeros(1, 12))
            _, td = env.step_and_maybe_reset(td)
        visited.detach()
    finally:
        env.close()
    _, same = visited.restep(4)
    _, again = visited.restep(4, {})
    _, coarse = visited.restep(2, {"timestep": 0.005})
    np.testing.assert_array_equal(same, again)
    # The same 10 ms at 200 Hz is close to, but not exactly, the 400 Hz result.
    assert 0 < np.abs(coarse - same).max() < 0.5
