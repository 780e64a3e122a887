"""The Warp backend on a GPU: a short correctness check, then env throughput at many robots.

    python -m sparsevis.bench.warp_gpu --out runs/warp_gpu        # scripts/warp_gpu_bench.sh runs it

1. check: 2 worlds on ``cuda`` against the CPU env on stairs, step by step from the CPU env's
   state (the equivalence test's procedure, tests/envs_warp), and ``check_env_specs``;
2. throughput: control steps/s of ``WarpLocomotionEnv`` at each robot count (1,024 / 4,096 /
   8,192 by default) with the physics sub-steps captured in a CUDA graph, the largest count
   again without the graph, and the CPU backend (one core) for scale;
3. a short training (``bench.warp_train.timed_training``): ``+gpu=warp`` (4,096 robots x 24
   steps, ``algo=ppo_gpu``, the learner on the same GPU), its frames/s over ``--train-iterations``
   iterations after an untimed first one, and the CPU backend's on every core at 64 robots for
   scale (a failure here is recorded, the env figures are kept);
4. writes ``figures.json`` and ``figures.md`` into ``--out`` (and prints the table).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np
import torch


def check_on_device(device: str, steps: int = 20) -> dict:
    """Largest differences between the Warp env on ``device`` and the CPU env, per quantity,
    over ``steps`` control steps from the same states (stairs, 2 robots, one dropped onto the
    course)."""
    import mujoco
    from torchrl.envs.utils import check_env_specs

    from sparsevis.envs import make_env
    from sparsevis.envs.factory import default_env_config
    from sparsevis.envs.warp import WarpLocomotionEnv
    from sparsevis.schema import EnvConfig, typed

    cfg = typed(
        EnvConfig, default_env_config(), "env", {"num_envs": 2, "task": {"terrain": "stairs", "vx": [0.3, 0.7]}}
    )
    cpu, wenv = make_env(cfg, seed=3), WarpLocomotionEnv(cfg, seed=3, device=device)
    tc, tw = cpu.reset(), wenv.reset()
    env0 = cpu.composer_envs[1]
    x = env0.task.terrain.start_x + 0.6
    d = env0.physics.data.ptr
    d.qpos[0], d.qpos[2] = x, float(env0.task.terrain.height_at(np.linspace(x - 0.6, x + 0.6, 49)).max()) + 0.5
    mujoco.mj_forward(env0.physics.model.ptr, d)
    worst: dict[str, float] = {}
    flags_equal = True
    rng = np.random.default_rng(0)
    for _ in range(steps):
        datas = [e.physics.data.ptr for e in cpu.composer_envs]
        wenv.set_state(*(np.stack([getattr(dd, k) for dd in datas]) for k in ("qpos", "qvel", "qacc_warmstart")))
        a = torch.as_tensor(rng.uniform(-0.5, 0.5, (2, 12)), dtype=torch.float32)
        tc.set("action", a)
        tw.set("action", a.to(device))
        oc, tc = cpu.step_and_maybe_reset(tc)
        ow, tw = wenv.step_and_maybe_reset(tw)
        for key in ("proprio", "rays", "reward", "base_pos"):
            diff = (oc["next", key].double() - ow["next", key].cpu().double()).abs()
            worst[key] = max(worst.get(key, 0.0), float(diff[torch.isfinite(diff)].max()))
        flags_equal &= all(
            torch.equal(oc["next", k], ow["next", k].cpu()) for k in ("terminated", "truncated", "success")
        )
    check_env_specs(wenv)
    cpu.close()
    wenv.close()
    return {"max_abs_diff": worst, "flags_equal": bool(flags_equal), "check_env_specs": True}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m sparsevis.bench.warp_gpu",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--device", default="cuda:0")
    parser.add_argument("--num-envs", type=int, nargs="+", default=[1024, 4096, 8192])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--terrain", default="flat")
    parser.add_argument("--out", type=Path, default=Path("runs/warp_gpu"))
    parser.add_argument("--train-iterations", type=int, default=3, help="timed PPO iterations (0: no training)")
    parser.add_argument("--train-num-envs", type=int, default=4096)
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    args.out.mkdir(parents=True, exist_ok=True)
    import mujoco_warp
    import warp as wp

    figures = {
        "device": torch.cuda.get_device_name(args.device) if args.device.startswith("cuda") else args.device,
        "versions": {
            "torch": torch.__version__,
            "warp": wp.__version__,
            "mujoco_warp": mujoco_warp.__version__,
            "python": platform.python_version(),
        },
        "terrain": args.terrain,
        "seconds": args.seconds,
        "rows": [],
    }
    t0 = time.perf_counter()
    figures["check"] = check_on_device(args.device)
    figures["check"]["seconds"] = time.perf_counter() - t0
    print("check:", json.dumps(figures["check"]), flush=True)
    figures["rows"] = _env_rates(args)
    figures["training"] = []
    if args.train_iterations > 0:
        figures["training"] = short_trainings(args.device, args.train_num_envs, args.train_iterations)
    (args.out / "figures.json").write_text(json.dumps(figures, indent=2))
    lines = _figures_table(figures, args)
    (args.out / "figures.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def _env_rates(args: argparse.Namespace) -> list[dict]:
    """The Warp env's control steps per second at each robot count (with CUDA graphs, and
    without at the largest), then the CPU env's at 64 robots on one core, as table rows."""
    from sparsevis.bench.warp_env import _rate
    from sparsevis.envs import make_env
    from sparsevis.envs.factory import default_env_config
    from sparsevis.envs.warp import WarpLocomotionEnv
    from sparsevis.schema import EnvConfig, typed

    cfg = typed(EnvConfig, default_env_config(), "env", {"task": {"terrain": args.terrain, "vx": 0.5}})
    rows = []
    for n, graph in [(n, True) for n in args.num_envs] + [(max(args.num_envs), False)]:
        t0 = time.perf_counter()
        env = WarpLocomotionEnv(cfg, num_envs=n, seed=0, device=args.device, cuda_graph=graph)
        build = time.perf_counter() - t0
        rate, parts = _rate(env, n, args.seconds, args.device)
        row = {
            "backend": "warp",
            "device": args.device,
            "num_envs": n,
            "cuda_graph": graph,
            "control_steps_per_s": rate,
            "physics_steps_per_s": rate * env._n_sub,
            "physics_share": parts.get("physics"),
            "build_s": build,
            "torch_max_mem_gb": (
                torch.cuda.max_memory_allocated(args.device) / 1e9 if args.device.startswith("cuda") else None
            ),
        }  # Warp's own pool not included
        rows.append(row)
        print(json.dumps(row), flush=True)
        env.close()
    env = make_env(num_envs=64, terrain=args.terrain, vx=0.5)
    rate, _ = _rate(env, 64, min(args.seconds, 5.0), "cpu")
    rows.append({"backend": "mujoco (CPU, one core)", "num_envs": 64, "control_steps_per_s": rate})
    env.close()
    return rows


def _figures_table(figures: dict, args: argparse.Namespace) -> list[str]:
    """``figures.md``'s lines: the env rates, the short trainings and the check."""
    v = figures["versions"]
    lines = [
        f"Warp backend on {figures['device']} ({args.terrain}, random actions, auto-reset; "
        f"torch {v['torch']}, warp {v['warp']}, mujoco_warp {v['mujoco_warp']})",
        "",
        "| backend | robots | CUDA graph | control steps/s | physics steps/s |",
        "|---|---:|---|---:|---:|",
    ]
    for r in figures["rows"]:
        lines.append(
            f"| {r['backend']} | {r['num_envs']:,} | {r.get('cuda_graph', '')} | "
            f"{r['control_steps_per_s']:,.0f} | {r.get('physics_steps_per_s', 0) or 0:,.0f} |"
        )
    if figures["training"]:
        lines += [
            "",
            "| short training | robots x steps | frames/s | collection s | update s |",
            "|---|---:|---:|---:|---:|",
        ]
        for r in figures["training"]:
            if "error" in r:
                lines.append(
                    f"| {r['backend']} | {r['num_envs']:,} x {r['rollout_steps']} | failed: {r['error']} | | |"
                )
            else:
                lines.append(
                    f"| {r['backend']} | {r['num_envs']:,} x {r['rollout_steps']} | {r['frames_per_s']:,.0f} | "
                    f"{r['collect_s']:.2f} | {r['update_s']:.2f} |"
                )
    lines += ["", f"check against the CPU env on {args.device}: {json.dumps(figures['check'])}"]
    return lines


def short_trainings(device: str, num_envs: int, iterations: int) -> list[dict]:
    """Frames/s of ``iterations`` PPO iterations of ``+gpu=warp`` on ``device`` (``num_envs``
    robots), then of the CPU backend (every core, 64 robots, the same PPO) for scale."""
    from sparsevis.bench.warp_train import timed_training
    from sparsevis.config import compose_plain, typed_config
    from sparsevis.training.checks import check_config

    runs = [
        (f"warp ({device}, learner there too)", ["+gpu=warp", f"device={device}", f"env.num_envs={num_envs}"]),
        ("mujoco (CPU, every core)", ["algo=ppo_gpu", "env.num_envs=64", "collector.workers=auto"]),
    ]
    rows = []
    for label, overrides in runs:
        cfg = compose_plain("train", ["run_dir=/tmp/sparsevis-bench", "progress=false", *overrides])
        size = typed_config("train", cfg)  # checked at composition: the row's size, also for a failed run
        row = {
            "backend": label,
            "num_envs": size.env.num_envs,
            "rollout_steps": size.algo.rollout_steps,
            "overrides": overrides,
        }
        try:
            settings, _ = check_config(cfg)
            row.update(timed_training(settings, iterations))
            if torch.device(device).type == "cuda" and label.startswith("warp"):
                row["torch_max_mem_gb"] = torch.cuda.max_memory_allocated(device) / 1e9
        except Exception as err:  # noqa: BLE001 - recorded: the env figures above are kept
            row["error"] = f"{type(err).__name__}: {err}"
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


if __name__ == "__main__":
    main()
