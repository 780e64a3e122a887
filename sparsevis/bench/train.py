"""``python -m sparsevis.bench train``: the training loop at the defaults, taken apart.

Three measurements in one run, each reported per 10,000 frames (100 s simulated):

1. the real loop: ``sparsevis.training``'s collector (every worker) and PPO update;
2. one worker's share of the robots collected in-process with a stopwatch on each part
   (``collection.PARTS``), scaled to the loop's workers (each worker has its own core);
3. physics on the visited states: the states a second in-process collection stepped
   through, re-stepped with raw ``mj_step`` on the same compiled models (``visited``).

The ceiling is what this machine allows with no env, sensor or collector cost: physics on
the visited states plus the measured update (collection and update take turns).
"""

from __future__ import annotations

import time
from typing import Sequence

import torch

from sparsevis.bench.collection import PARTS, record_visited, time_collection, worker_collector
from sparsevis.bench.report import Table

PER = 10_000  # frames a figure is reported for
UPDATE_PARTS = ("gae", "loss_forward", "backward", "optimizer")


def bench_train(iterations: int = 3, overrides: Sequence[str] = ()) -> Table:
    from sparsevis.config import compose, typed_config
    from sparsevis.envs.task_spec import FixedTerrainSampler
    from sparsevis.training.checks import resolve_workers, usable_cores
    from sparsevis.training.factories import make_learner

    cfg = typed_config("train", compose("train", ["run_dir=/tmp/sparsevis-bench", *overrides]))
    workers = resolve_workers(cfg)
    env_cfg = cfg.env
    n_sub = int(round(env_cfg.control_dt / env_cfg.physics_dt))
    dt = float(env_cfg.control_dt)
    # The warm-up stage's task (the default run starts there): flat ground, forward commands.
    sampler = FixedTerrainSampler("flat", (0.0, 0.7), (0.0, 0.0), zero_below=0.15)
    torch.manual_seed(0)
    actor, critic, norm, loss, gae, optim = make_learner(cfg, None)

    # 1. the real loop
    collect, update, update_parts, frames = _time_loop(cfg, sampler, iterations, actor, norm, loss, gae, optim)
    per = PER / frames
    loop_collect, loop_update = sum(collect) * per, sum(update) * per

    # 2. one worker's share, in-process, part by part (the policy as trained so far)
    worker = worker_collector(cfg, actor, sampler, seed=0)
    try:
        parts, share_frames = time_collection(worker, actor, iterations)
    finally:
        worker.shutdown()
    # 3. physics on the visited states of the same share
    worker = worker_collector(cfg, actor, sampler, seed=1)
    try:
        visited, visited_frames = record_visited(worker, iterations)
    finally:
        worker.shutdown()
    physics_s, _ = visited.restep(n_sub)
    torch.set_num_threads(usable_cores())

    scale = PER / share_frames / workers  # one core's seconds -> the loop's, per 10k frames
    visited_physics = physics_s * PER / visited_frames / workers
    table = Table(
        f"python -m sparsevis.bench train {' '.join(overrides)}".strip(),
        f"per {PER:,} frames ({PER * dt:.0f} s simulated): {env_cfg.num_envs} robots on "
        f"{workers} worker(s), physics {1 / env_cfg.physics_dt:.0f} Hz, "
        f"control {1 / dt:.0f} Hz",
    )
    table.row("physics on the visited states (raw mj_step, same models)", visited_physics)
    collection_parts = sum(parts.values()) * scale
    for key in PARTS:
        table.row(f"  collection: {key}", parts[key] * scale, share=parts[key] * scale / collection_parts)
    table.row("= collection, one worker's share in-process (scaled)", collection_parts)
    non_physics = 1.0 - parts["physics"] * scale / collection_parts
    table.note(f"non-physics share of collection: {non_physics:.0%}")
    table.row(f"collection measured ({workers} workers)", loop_collect)
    for key in (*UPDATE_PARTS, "stats_and_sync"):
        table.row(f"  update: {key}", update_parts.get(key, 0.0) * per)
    table.row("= PPO update measured", loop_update)
    loop = loop_collect + loop_update
    table.row("whole loop", loop, rate=f"{PER / loop:,.0f} frames/s = {PER * dt / loop:.0f}x real time")
    ceiling = visited_physics + loop_update
    table.row(
        "ceiling: visited-state physics + update",
        ceiling,
        rate=f"{PER / ceiling:,.0f} frames/s = {PER * dt / ceiling:.0f}x real time",
    )
    table.note(f"the loop runs at {ceiling / loop:.0%} of the ceiling")
    return table


def _time_loop(cfg, sampler, iterations: int, actor, norm, loss, gae, optim) -> tuple[list, list, dict, int]:
    """The training loop's collection and update times per iteration (the first, with the
    workers' start-up, left out), the update's parts summed, and the frames timed."""
    from sparsevis.training.factories import make_collector
    from sparsevis.training.update import ppo_update

    collector = make_collector(cfg, actor, sampler, seed=0)
    collect, update, update_parts, frames = [], [], {}, 0
    try:
        t0 = time.perf_counter()
        for i, batch in enumerate(collector):
            collect_s = time.perf_counter() - t0
            t1 = time.perf_counter()
            parts = {} if i > 0 else None
            ppo_update(batch, loss, gae, optim, cfg.algo, cfg.policy.min_std, actor, times=parts)
            t2 = time.perf_counter()
            norm.update(torch.cat([batch.get(k) for k in cfg.policy.obs_keys], dim=-1))
            collector.update_policy_weights_()
            update_s = time.perf_counter() - t1
            if i > 0:  # the first iteration includes worker start-up
                frames += batch.numel()
                collect.append(collect_s), update.append(update_s)
                parts["stats_and_sync"] = time.perf_counter() - t2
                for k, v in parts.items():
                    update_parts[k] = update_parts.get(k, 0.0) + v
            if i >= iterations:
                break
            t0 = time.perf_counter()
    finally:
        collector.shutdown()
    return collect, update, update_parts, frames
