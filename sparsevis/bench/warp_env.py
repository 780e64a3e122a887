"""``python -m sparsevis.bench env --backend warp``: the Warp backend beside the CPU env.

Both backends step the same task with the same random actions U(-a, a) (``bench.env``'s
``ACTION_AMPLITUDE``), with auto-reset (``step_and_maybe_reset``), for ``seconds`` each, in
this process: the CPU env (``make_env``, one core) at each robot count, then the Warp env on
its device (``"cpu"`` here: Warp's CPU device; ``"cuda"`` on a GPU). Kernel compilation and,
on CUDA, the graph capture are warmed up before timing.
"""

from __future__ import annotations

import time
from typing import Sequence

import torch

from sparsevis.bench.env import ACTION_AMPLITUDE
from sparsevis.bench.report import Table


def _rate(env, num_envs: int, seconds: float, device) -> tuple[float, dict]:
    td = env.reset()
    for _ in range(3):  # warm-up: compilation, graph capture, caches
        td.set("action", torch.empty(num_envs, 12, device=device).uniform_(-ACTION_AMPLITUDE, ACTION_AMPLITUDE))
        _, td = env.step_and_maybe_reset(td)
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize(device)
    env.step_times = {}
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        td.set("action", torch.empty(num_envs, 12, device=device).uniform_(-ACTION_AMPLITUDE, ACTION_AMPLITUDE))
        _, td = env.step_and_maybe_reset(td)
        n += num_envs
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize(device)
    total = time.perf_counter() - t0
    times, env.step_times = env.step_times, None
    return n / total, {k: v / total for k, v in times.items()}


def bench_env_warp(
    num_envs_list: Sequence[int] = (1, 16, 64),
    seconds: float = 3.0,
    terrain: str = "flat",
    device: str = "cpu",
    cpu_num_envs: Sequence[int] | None = None,
) -> Table:
    """Control steps/s of the CPU env and of the Warp env (``device``), side by side."""
    from sparsevis.envs import make_env
    from sparsevis.envs.factory import default_env_config
    from sparsevis.envs.warp import WarpLocomotionEnv
    from sparsevis.schema import EnvConfig, retyped, typed

    table = Table(
        "python -m sparsevis.bench env --backend warp",
        f"control steps/s, {terrain} terrain, random actions U(-{ACTION_AMPLITUDE}, {ACTION_AMPLITUDE}), "
        f"auto-reset; seconds per 10,000 control steps; Warp device {device!r}",
    )
    for num_envs in num_envs_list if cpu_num_envs is None else cpu_num_envs:
        env = make_env(num_envs=num_envs, terrain=terrain, vx=0.5)
        rate, _ = _rate(env, num_envs, seconds, "cpu")
        table.row(f"CPU backend (mujoco), {num_envs} robots", 1e4 / rate, rate=f"{rate:,.0f} control steps/s")
        env.close()
    cfg = typed(EnvConfig, default_env_config(), "env", {"task": {"terrain": terrain, "vx": 0.5}})
    for num_envs in num_envs_list:
        t0 = time.perf_counter()
        env = WarpLocomotionEnv(cfg, num_envs=num_envs, seed=0, device=device)
        build = time.perf_counter() - t0
        rate, parts = _rate(env, num_envs, seconds, device)
        table.row(
            f"Warp backend ({device}), {num_envs} robots",
            1e4 / rate,
            rate=f"{rate:,.0f} control steps/s ({rate * env._n_sub:,.0f} physics steps/s); physics "
            f"{parts.get('physics', 0):.0%}; built in {build:.1f} s",
        )
        env.close()
    n_reset = max(num_envs_list)
    cfg = retyped(EnvConfig, cfg, "env", {"task": {"terrain": "stairs"}})
    env = WarpLocomotionEnv(cfg, num_envs=n_reset, seed=0, device=device)
    env.reset()
    model, k, t0 = env.wp_model, 5, time.perf_counter()
    for _ in range(k):
        env.reset()  # every world: new terrain rows, robot placed, kinematics, first observation
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize(device)
    reset_ms = (time.perf_counter() - t0) / (k * n_reset) * 1e3
    table.note(
        f"Warp reset with a new stairs terrain: {reset_ms:.2f} ms per world (batch of {n_reset}); "
        f"the model was rebuilt: {env.wp_model is not model}"
    )
    env.close()
    table.note(
        "The CPU backend steps its robots one after another on one core; the Warp backend all "
        "worlds at once on its device (on Warp's CPU device the kernels run on the host, one launch after another)."
    )
    return table
