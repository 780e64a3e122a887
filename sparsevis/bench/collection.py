"""Where collection time goes: one collector worker's share of the robots, in-process on one
core, with a stopwatch on each part of a step.

Parts (seconds, summed over the timed iterations): ``physics`` (the env's sub-steps),
``rays`` (the ray fans), ``env_other`` (the rest of the batched env step: measurements,
rewards, falls, output TensorDict), ``resets``, ``transforms`` (the sensor pipeline and the
episode statistics around the env, torchrl's step plumbing included), ``policy`` (actor
inference) and ``collector`` (the rest: the collector's own bookkeeping and buffers).
"""

from __future__ import annotations

import functools
import time
from dataclasses import replace

import torch

from sparsevis.bench.visited import VisitedStates
from sparsevis.schema import TrainConfig

PARTS = ("physics", "rays", "env_other", "resets", "transforms", "policy", "collector")


def _timed(obj, name: str, sink: dict, key: str) -> None:
    """Replace ``obj.name`` (an instance attribute) by a version adding its seconds to sink[key]."""
    fn = getattr(obj, name)

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        t = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            sink[key] = sink.get(key, 0.0) + time.perf_counter() - t

    setattr(obj, name, wrapper)


def worker_collector(settings: TrainConfig, actor, sampler, seed: int = 0):
    """An in-process torchrl ``Collector`` over one worker's share of ``env.num_envs``."""
    from sparsevis.training.checks import resolve_workers
    from sparsevis.training.factories import make_collector

    workers = resolve_workers(settings)
    share = replace(
        settings,
        env=replace(settings.env, num_envs=settings.env.num_envs // workers),
        collector=replace(settings.collector, workers=1),
    )
    collector = make_collector(share, actor, sampler, seed=seed)
    torch.set_num_threads(1)  # a worker's thread count (make_collector gave the learner all)
    return collector


def time_collection(collector, actor, iterations: int) -> tuple[dict, int]:
    """Seconds per part (``PARTS``) over ``iterations`` batches after one warm-up batch, and
    the frames they hold."""
    env = collector.env
    base = env.base_env
    raw: dict = {}
    base.step_times = {}
    _timed(base, "_reset", raw, "resets")
    _timed(base, "_step", raw, "base_step")
    _timed(env, "step_and_maybe_reset", raw, "env_total")
    started = {}
    pre = actor.register_forward_pre_hook(lambda m, a: started.__setitem__("t", time.perf_counter()))
    post = actor.register_forward_hook(
        lambda m, a, o: raw.__setitem__("policy", raw.get("policy", 0.0) + time.perf_counter() - started["t"])
    )
    batches = iter(collector)
    try:
        next(batches)  # warm-up: the first batch includes start-up
        raw.clear()
        base.step_times.clear()
        frames, t0 = 0, time.perf_counter()
        for _ in range(iterations):
            frames += next(batches).numel()
        total = time.perf_counter() - t0
        st = dict(base.step_times)
    finally:
        pre.remove(), post.remove()
        base.step_times = None
    parts = {
        "physics": st.get("physics", 0.0),
        "rays": st.get("rays", 0.0),
        "env_other": st.get("env_other", 0.0),
        "resets": raw.get("resets", 0.0),
        "transforms": raw.get("env_total", 0.0) - raw.get("base_step", 0.0) - raw.get("resets", 0.0),
        "policy": raw.get("policy", 0.0),
    }
    parts["collector"] = total - sum(parts.values())
    return parts, frames


def record_visited(collector, iterations: int) -> tuple[VisitedStates, int]:
    """Run ``iterations`` batches (after a warm-up) recording every visited state."""
    batches = iter(collector)
    next(batches)
    visited = VisitedStates(collector.env.base_env)
    frames = 0
    try:
        for _ in range(iterations):
            frames += next(batches).numel()
    finally:
        visited.detach()
    return visited, frames
