"""``python -m sparsevis.bench env``: the env alone, against raw physics in the same run.

Random actions U(-a, a) around the nominal pose (a = ``ACTION_AMPLITUDE``): the robots
stand, so the figures are those of standing robots. "x raw" compares with raw ``mj_step`` on
the states the batched env itself visited (``visited``), so an env that simulated harder
states would not look slower than it is.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np
import torch

from sparsevis.bench.report import Table
from sparsevis.bench.visited import VisitedStates

ACTION_AMPLITUDE = 0.1


def bench_env(num_envs_list: Sequence[int] = (1, 16, 64, 100), seconds: float = 3.0, terrain: str = "flat") -> Table:
    from sparsevis.envs import make_env

    table = Table(
        "python -m sparsevis.bench env",
        f"control steps/s on one core, {terrain} terrain, random actions U(-{ACTION_AMPLITUDE}, "
        f"{ACTION_AMPLITUDE}); seconds per 10,000 control steps",
    )
    env = make_env(num_envs=1, terrain=terrain, vx=0.5)
    env.reset()
    n_sub = int(round(env.config.control_dt / env.config.physics_dt))
    cenv = env.composer_envs[0]
    rng = np.random.default_rng(0)
    cenv.reset()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        if cenv.step(rng.uniform(-ACTION_AMPLITUDE, ACTION_AMPLITUDE, 12)).last():
            cenv.reset()
        n += 1
    table.row("composer.Environment.step", (time.perf_counter() - t0) / n * 1e4)
    env.close()

    for num_envs in num_envs_list:
        env = make_env(num_envs=num_envs, terrain=terrain, vx=0.5)
        td = env.reset()
        env.step_times = {}
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            td.set("action", torch.empty(num_envs, 12).uniform_(-ACTION_AMPLITUDE, ACTION_AMPLITUDE))
            _, td = env.step_and_maybe_reset(td)
            n += num_envs
        total = time.perf_counter() - t0
        times, env.step_times = env.step_times, None
        # The same number of steps again, recording the states for raw physics.
        visited = VisitedStates(env)
        for _ in range(max(1, n // num_envs)):
            td.set("action", torch.empty(num_envs, 12).uniform_(-ACTION_AMPLITUDE, ACTION_AMPLITUDE))
            _, td = env.step_and_maybe_reset(td)
        visited.detach()
        raw, _ = visited.restep(n_sub)
        raw_per = raw / len(visited.records) * 1e4
        per = total / n * 1e4
        table.row(
            f"batched TorchRL env, {num_envs} robots",
            per,
            rate=f"{n / total:,.0f} control steps/s; physics {times['physics'] / total:.0%}, "
            f"rays {times['rays'] / total:.0%}; raw mj_step on its visited states "
            f"{raw_per:.3f} s = {raw_per / per:.2f} of the env",
        )
        env.close()

    n_reset = 16
    env = make_env(num_envs=n_reset, terrain="stairs")
    model = env.composer_envs[0].physics.model.ptr
    k, t0 = 20, time.perf_counter()
    for _ in range(k):
        env.reset()  # every sub-env: new terrain, robot placed, first observation
    reset_ms = (time.perf_counter() - t0) / (k * n_reset) * 1e3
    recompiled = env.composer_envs[0].physics.model.ptr is not model
    table.note(
        f"reset with a new stairs terrain: {reset_ms:.2f} ms per robot (batch of {n_reset}); "
        f"the model was recompiled: {recompiled}"
    )
    env.close()
    return table
