"""``python -m sparsevis.bench physics``: solver and contact options on the visited states.

The states one worker's share of a default training run visits (``visited``) are
re-stepped for one control step under each option set; the table gives the time against
the config's own options, measured interleaved in the same run (median of ``repeats``),
and how far the state after one control step moves (max over qpos and qvel entries,
median and 99th percentile over the states). A 200 Hz variant steps 2 x 5 ms instead of
4 x 2.5 ms, so its deviation also holds the integration error of the larger step.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import mujoco
import numpy as np

from sparsevis.bench.collection import record_visited, worker_collector
from sparsevis.bench.report import Table

VARIANTS: Mapping[str, Mapping[str, float]] = {
    "tolerance 1e-6": {"tolerance": 1e-6},
    "tolerance 1e-5": {"tolerance": 1e-5},
    "ls_tolerance 0.1": {"ls_tolerance": 0.1},
    "ls_iterations 10": {"ls_iterations": 10},
    "iterations 10": {"iterations": 10},
    "impratio 1": {"impratio": 1.0},
    "pyramidal cone": {"cone": int(mujoco.mjtCone.mjCONE_PYRAMIDAL)},
    "no Euler damping": {"disableflags": int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP)},
    "implicitfast integrator": {"integrator": int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)},
    "200 Hz physics (timestep 5 ms)": {"timestep": 0.005},
}


def bench_physics(iterations: int = 1, repeats: int = 3, overrides: Sequence[str] = ()) -> Table:
    from sparsevis.config import compose, typed_config
    from sparsevis.envs.task_spec import FixedTerrainSampler
    from sparsevis.training.factories import make_learner

    cfg = typed_config("train", compose("train", ["run_dir=/tmp/sparsevis-bench", *overrides]))
    control_dt, physics_dt = cfg.env.control_dt, cfg.env.physics_dt
    sampler = FixedTerrainSampler("flat", (0.0, 0.7), (0.0, 0.0), zero_below=0.15)
    actor, *_ = make_learner(cfg, cfg.init_from)
    collector = worker_collector(cfg, actor, sampler, seed=0)
    try:
        visited, _ = record_visited(collector, iterations)
    finally:
        collector.shutdown()
    base_sub = int(round(control_dt / physics_dt))

    def n_sub(options):
        return int(round(control_dt / options.get("timestep", physics_dt)))

    seconds = {name: [] for name in ("config", *VARIANTS)}
    ends = {}
    for _ in range(repeats):  # interleaved, so that a slow spell of the machine hits all alike
        s, ends["config"] = visited.restep(base_sub)
        seconds["config"].append(s)
        for name, options in VARIANTS.items():
            s, ends[name] = visited.restep(n_sub(options), options)
            seconds[name].append(s)
    ref, ref_end = np.median(seconds["config"]), ends["config"]
    nq = visited.models[0].nq
    per = 1e4 / len(visited.records)
    table = Table(
        f"python -m sparsevis.bench physics {' '.join(overrides)}".strip(),
        f"{len(visited.records):,} visited states re-stepped one control step; seconds "
        f"per 10,000 control steps on one core (median of {repeats})",
    )
    table.row("the config's options", ref * per)
    for name in VARIANTS:
        dq = np.abs(ends[name][:, :nq] - ref_end[:, :nq]).max(axis=1)
        dv = np.abs(ends[name][:, nq:] - ref_end[:, nq:]).max(axis=1)
        table.row(
            name,
            np.median(seconds[name]) * per,
            rate=f"{np.median(seconds[name]) / ref:.2f}x time; max dqpos {np.median(dq):.1e} (p99 "
            f"{np.percentile(dq, 99):.1e}), max dqvel {np.median(dv):.1e} (p99 {np.percentile(dv, 99):.1e})",
        )
    return table
