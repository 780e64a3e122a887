"""Throughput benchmarks that print figures, with ratios against raw physics measured in the
same run (never timed assertions in tests).

    python -m sparsevis.bench env      # raw mj_step vs composer env vs batched TorchRL env, reset cost
    python -m sparsevis.bench train    # the training loop: collection + PPO update, real-time factor

Ratios: a control step is ``control_dt / physics_dt`` (4) ``mj_step`` calls, so
"x raw" = (control steps/s * 4) / (raw mj_step/s), per core used.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

ACTION_AMPLITUDE = 0.1  # random actions U(-a, a): small enough that the robot keeps standing, so raw
# physics and the envs simulate the same contact states (a fallen robot is ~4x slower to simulate)


def _raw_mj_step_rate(physics, nominal, action_scale: float, n_sub: int, seconds: float,
                      episode_steps: int, amplitude: float = ACTION_AMPLITUDE) -> float:
    """mj_step calls per second on a copy of a compiled model, driven like the benchmarked
    envs: random joint targets (nominal + scale * U(-a, a)) held for ``n_sub`` steps, the
    state put back to standing every ``episode_steps`` control steps."""
    import mujoco

    m, d = physics.model.ptr, mujoco.MjData(physics.model.ptr)
    qpos0 = physics.data.qpos.copy()
    rng = np.random.default_rng(0)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        d.qpos[:], d.qvel[:] = qpos0, 0.0
        for _ in range(episode_steps):
            d.ctrl[:] = nominal + action_scale * rng.uniform(-amplitude, amplitude, 12)
            mujoco.mj_step(m, d, n_sub)
        n += episode_steps * n_sub
    return n / (time.perf_counter() - t0)


def bench_env(num_envs_list=(1, 16, 64, 100), seconds: float = 3.0, terrain: str = "flat") -> None:
    from sparsevis.envs import make_env

    env = make_env(num_envs=1, terrain=terrain, vx=0.5)
    env.reset()
    cenv = env.composer_envs[0]
    n_sub = int(round(env._cfg["control_dt"] / env._cfg["physics_dt"]))
    robot = env._cfg["robot"]
    raw = _raw_mj_step_rate(cenv.physics, np.asarray(robot["nominal_pose"]), robot["action_scale"],
                            n_sub, seconds, episode_steps=200)
    print(f"raw mj_step (same compiled model, 1 core): {raw:,.0f} steps/s "
          f"= {raw / n_sub:,.0f} control steps/s")

    rng = np.random.default_rng(0)
    cenv.reset()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        ts = cenv.step(rng.uniform(-ACTION_AMPLITUDE, ACTION_AMPLITUDE, 12))
        if ts.last():
            cenv.reset()
        n += 1
    rate = n / (time.perf_counter() - t0)
    print(f"composer.Environment.step: {rate:,.0f} control steps/s = {rate * n_sub / raw:.2f} x raw")

    for num_envs in num_envs_list:
        env = make_env(num_envs=num_envs, terrain=terrain, vx=0.5)
        td = env.reset()
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            td.set("action", torch.empty(num_envs, 12).uniform_(-ACTION_AMPLITUDE, ACTION_AMPLITUDE))
            _, td = env.step_and_maybe_reset(td)
            n += num_envs
        rate = n / (time.perf_counter() - t0)
        print(f"batched TorchRL env, num_envs={num_envs:4d}: {rate:,.0f} control steps/s "
              f"= {rate * n_sub / raw:.2f} x raw (1 core)")
        env.close()

    n_reset = 16
    env = make_env(num_envs=n_reset, terrain="stairs")
    model = env.composer_envs[0].physics.model.ptr
    k, t0 = 20, time.perf_counter()
    for _ in range(k):
        env.reset()  # every sub-env: new terrain, robot placed, first observation
    reset_ms = (time.perf_counter() - t0) / (k * n_reset) * 1e3
    cenv = env.composer_envs[0]
    recompiled = cenv.physics.model.ptr is not model
    cenv.reset()  # composer compiles once more on its first reset, then never again
    t0 = time.perf_counter()
    for _ in range(k):
        cenv.reset()
    composer_ms = (time.perf_counter() - t0) / k * 1e3
    print(f"reset with a new stairs terrain: {reset_ms:.2f} ms per sub-env (batched env of {n_reset}, "
          f"incl. TorchRL), composer.Environment.reset {composer_ms:.2f} ms; batched resets "
          f"recompiled the model: {recompiled}")


def bench_train(iterations: int = 3, seconds: float = 3.0, overrides=()) -> None:
    """The training loop of ``sparsevis.train`` on its defaults (100 envs, every core):
    collection and PPO-update time per iteration, frames/s and real-time factor, beside raw
    physics measured in the same run."""
    from sparsevis.config import compose, to_container
    from sparsevis.train import make_collector, make_learner, ppo_update, resolve_workers

    cfg = to_container(compose("train", ["run_dir=/tmp/sparsevis-bench", *overrides]))
    workers = resolve_workers(cfg)
    from sparsevis.envs import make_env

    env = make_env(num_envs=1)
    env.reset()
    robot = env._cfg["robot"]
    n_sub = int(round(cfg["env"]["control_dt"] / cfg["env"]["physics_dt"]))
    raw = _raw_mj_step_rate(env.composer_envs[0].physics, np.asarray(robot["nominal_pose"]),
                            robot["action_scale"], n_sub, seconds, episode_steps=200)
    print(f"raw mj_step: {raw:,.0f} steps/s per core = {raw / n_sub * workers:,.0f} control steps/s "
          f"on {workers} cores = {raw / n_sub * workers * cfg['env']['control_dt']:.0f}x real time")
    torch.set_num_threads(max(1, workers))
    actor, critic, norm, loss, gae, optim = make_learner(cfg, None)
    from sparsevis.envs.task_spec import FixedTerrainSampler

    sampler = FixedTerrainSampler("flat", (0.0, 0.7), (0.0, 0.0), zero_below=0.15)
    collector = make_collector(cfg, actor, sampler, seed=0)
    dt = cfg["env"]["control_dt"]
    updates = []
    try:
        t0 = time.perf_counter()
        for i, batch in enumerate(collector):
            collect_s = time.perf_counter() - t0
            t1 = time.perf_counter()
            ppo_update(batch, loss, gae, optim, cfg["algo"], cfg["policy"]["min_std"], actor)
            collector.update_policy_weights_()
            update_s = time.perf_counter() - t1
            n = batch.numel()
            if i > 0:  # the first iteration includes worker start-up
                updates.append(update_s)
                print(f"iteration {i}: {n} frames, collect {collect_s:.2f} s ({n / collect_s:,.0f} steps/s), "
                      f"update {update_s:.2f} s; loop {n / (collect_s + update_s):,.0f} steps/s = "
                      f"{n * dt / (collect_s + update_s):.0f}x real time "
                      f"({n / (collect_s + update_s) * n_sub / (raw * workers):.2f} x raw physics)")
            if i >= iterations:
                break
            t0 = time.perf_counter()
    finally:
        collector.shutdown()
    # What this machine allows at best: raw physics on every core with no env, sensor or
    # collector cost, plus the measured update (collection and update take turns).
    physics_s = n * n_sub / (raw * workers)
    update_s = float(np.median(updates))
    print(f"ceiling: raw physics {physics_s:.2f} s + update {update_s:.2f} s per {n} frames = "
          f"{n * dt / (physics_s + update_s):.0f}x real time")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m sparsevis.bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("what", choices=["env", "train"])
    parser.add_argument("--seconds", type=float, default=3.0, help="duration of each measurement")
    parser.add_argument("--num-envs", type=int, nargs="*", default=[1, 16, 64, 100])
    parser.add_argument("--iterations", type=int, default=3, help="train: PPO iterations timed")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    if args.what == "env":
        bench_env(tuple(args.num_envs), args.seconds)
    else:
        bench_train(args.iterations, args.seconds)


if __name__ == "__main__":
    main()
