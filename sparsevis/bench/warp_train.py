"""``python -m sparsevis.bench train --backend warp``: a short training on the Warp backend
beside the same training on the CPU backend, in one run.

Both run the real loop's pieces (``training.factories``' collector and learner, ``ppo_update``,
the observation statistics) on one config: the CPU backend with its collector workers on the
CPU, the Warp backend in one process on ``device`` with the learner there too. The first
iteration (worker start-up, Warp's kernel loading, the CUDA graph capture) is not timed.

Defaults: on Warp's CPU device, where the kernels run on the host one launch after another,
16 robots x 16 control steps (``SMALL``); on ``cuda`` the config as given (``+gpu=warp``:
4,096 x 24).
"""

from __future__ import annotations

import time
from typing import Sequence

import torch

from sparsevis.bench.report import Table
from sparsevis.schema import TrainConfig

#: The batch on Warp's CPU device when no override names one (256 frames per iteration).
SMALL = ("env.num_envs=16", "algo.rollout_steps=16")


def timed_training(cfg: TrainConfig, iterations: int, seed: int = 0) -> dict:
    """``iterations`` timed PPO iterations (after an untimed first one) of ``cfg`` on the warm-up
    stage's task: frames, seconds collecting and updating, and the untimed first iteration."""
    from sparsevis.envs.task_spec import FixedTerrainSampler
    from sparsevis.training.checks import resolve_device, resolve_workers
    from sparsevis.training.factories import make_collector, make_learner
    from sparsevis.training.update import ppo_update

    device = resolve_device(cfg)
    sync = (lambda: torch.cuda.synchronize(device)) if device.type == "cuda" else (lambda: None)
    sampler = FixedTerrainSampler("flat", (0.0, 0.7), (0.0, 0.0), zero_below=0.15)
    torch.manual_seed(seed)
    actor, critic, norm, loss, gae, optim = make_learner(cfg, None)
    obs_keys = cfg.policy.obs_keys
    out = {"frames": 0, "collect_s": 0.0, "update_s": 0.0, "workers": resolve_workers(cfg)}
    t_start = time.perf_counter()
    collector = make_collector(cfg, actor, sampler, seed=seed)
    try:
        t0 = time.perf_counter()
        for i, batch in enumerate(collector):
            sync()
            t1 = time.perf_counter()
            ppo_update(batch, loss, gae, optim, cfg.algo, cfg.policy.min_std, actor)
            norm.update(torch.cat([batch.get(k) for k in obs_keys], dim=-1))
            collector.update_policy_weights_()
            sync()
            t2 = time.perf_counter()
            if i == 0:
                out["first_iteration_s"] = t2 - t_start
            else:
                out["frames"] += batch.numel()
                out["collect_s"] += t1 - t0
                out["update_s"] += t2 - t1
            if i >= iterations:
                break
            t0 = time.perf_counter()
    finally:
        collector.shutdown()
    out["frames_per_s"] = out["frames"] / (out["collect_s"] + out["update_s"])
    return out


def backend_configs(overrides: Sequence[str], device: str) -> tuple[dict, dict]:
    """(CPU backend's, Warp backend's) training config of one command line."""
    from sparsevis.config import compose_plain

    if torch.device(device).type == "cpu" and not any(
        o.split("=")[0].lstrip("+") in ("env.num_envs", "algo.rollout_steps", "gpu") for o in overrides
    ):
        overrides = (*SMALL, *overrides)
    base = ["run_dir=/tmp/sparsevis-bench", "progress=false", *overrides]
    # the CPU env: the command line's collector workers, else one per core (not +gpu=warp's 1);
    # the Warp env: one process
    workers = [] if any(o.startswith("collector.workers=") for o in overrides) else ["collector.workers=auto"]
    cpu = compose_plain("train", [*base, "env.backend=mujoco", "device=cpu", *workers])
    warp = compose_plain("train", [*base, "env.backend=warp", f"device={device}", "collector.workers=1"])
    return cpu, warp


def bench_train_warp(iterations: int = 2, overrides: Sequence[str] = (), device: str = "cpu") -> Table:
    """Frames/s of a short training on the CPU backend and on the Warp backend, side by side."""
    from sparsevis.training.checks import check_config

    # a bad override or device fails before either training starts
    cpu_cfg, warp_cfg = (check_config(cfg)[0] for cfg in backend_configs(overrides, device))
    env_cfg, algo = warp_cfg.env, warp_cfg.algo
    per = 10_000
    table = Table(
        f"python -m sparsevis.bench train --backend warp --device {device} {' '.join(overrides)}".strip(),
        f"seconds per {per:,} frames of a short training ({iterations} timed iterations of "
        f"{env_cfg.num_envs} robots x {algo.rollout_steps} control steps, "
        f"{algo.epochs} epochs x {algo.minibatches} minibatches); warm-up stage task",
    )
    rates = {}
    for label, cfg in (("CPU backend (mujoco)", cpu_cfg), (f"Warp backend ({device})", warp_cfg)):
        r = timed_training(cfg, iterations)
        scale = per / r["frames"]
        where = f"{r['workers']} collector worker(s)" if cfg is cpu_cfg else f"one process, learner on {device}"
        table.row(f"{label}: collection", r["collect_s"] * scale)
        table.row(f"{label}: PPO update", r["update_s"] * scale)
        table.row(
            f"= {label}, {where}",
            (r["collect_s"] + r["update_s"]) * scale,
            rate=f"{r['frames_per_s']:,.0f} frames/s; first iteration {r['first_iteration_s']:.1f} s (untimed)",
        )
        rates[label] = r["frames_per_s"]
    cpu_rate, warp_rate = rates.values()
    table.note(f"Warp / CPU backend: {warp_rate / cpu_rate:.2f}x the frames/s")
    if torch.device(device).type == "cpu":
        table.note(
            "On Warp's CPU device the kernels run on the host (it is there to test them); "
            "the figures that matter come from a GPU (scripts/warp_gpu_bench.sh)."
        )
    return table
