"""Command line of ``sparsevis.bench`` (see the package docstring)."""

from __future__ import annotations

import argparse
import os
import shlex
from pathlib import Path

import torch

import sparsevis.bench as package


def main(argv=None) -> None:
    parser = _parser()
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    if args.what == "train":
        _train(parser, args)
    elif args.what == "env":
        if args.backend == "warp":
            from sparsevis.bench.warp_env import bench_env_warp

            print(bench_env_warp(tuple(args.num_envs or (1, 16, 64)), args.seconds, device=args.device))
        else:
            from sparsevis.bench.env import bench_env

            print(bench_env(tuple(args.num_envs or (1, 16, 64, 100)), args.seconds))
    elif args.what == "physics":
        from sparsevis.bench.physics import bench_physics

        print(bench_physics(repeats=args.repeats, overrides=args.overrides))
    else:
        _compare(parser, args)
    os.sys.stdout.flush()


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m sparsevis.bench",
        description=package.__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="what", required=True)
    train = sub.add_parser("train", help="the training loop at the defaults, part by part")
    train.add_argument("--iterations", type=int, default=3, help="PPO iterations timed")
    train.add_argument(
        "--backend",
        choices=("mujoco", "warp"),
        default="mujoco",
        help="warp: a short training on the Warp backend beside the CPU one, in the same run",
    )
    train.add_argument("--device", default="cpu", help="with --backend warp: the Warp env's and learner's device")
    train.add_argument("overrides", nargs="*", help="config overrides, e.g. env.physics_dt=0.005")
    env = sub.add_parser("env", help="the env alone against raw physics")
    env.add_argument("--seconds", type=float, default=3.0, help="duration of each measurement")
    env.add_argument(
        "--num-envs",
        type=int,
        nargs="*",
        default=None,
        help="robot counts (default 1 16 64 100; with --backend warp 1 16 64)",
    )
    env.add_argument(
        "--backend",
        choices=("mujoco", "warp"),
        default="mujoco",
        help="warp: the Warp backend beside the CPU one, in the same run",
    )
    env.add_argument("--device", default="cpu", help="the Warp backend's device (cpu, cuda)")
    physics = sub.add_parser("physics", help="solver and contact options on visited states")
    physics.add_argument("--repeats", type=int, default=3)
    physics.add_argument("overrides", nargs="*", help="config overrides (init_from=NAME: its visited states)")
    cmp = sub.add_parser("compare", help="the training loop of source trees side by side")
    cmp.add_argument("--baseline", type=Path, required=True, help="a checkout of the baseline commit")
    cmp.add_argument(
        "--variant",
        nargs="+",
        action="append",
        default=[],
        metavar=("LABEL TREE", "OVERRIDE"),
        help="a tree to compare (default: this one) and its overrides; repeatable",
    )
    cmp.add_argument("--frames", type=int, default=60_000)
    cmp.add_argument("--repeats", type=int, default=2)
    cmp.add_argument("--common", default="", help="overrides for every run, e.g. 'env.num_envs=50'")
    return parser


def _train(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    if args.backend == "warp":
        from sparsevis.bench.warp_train import bench_train_warp

        print(bench_train_warp(args.iterations, args.overrides, device=args.device))
        return
    if args.device != "cpu":
        parser.error(
            f"--device {args.device}: the CPU backend's bench trains on the CPU; use --backend warp for another device"
        )
    from sparsevis.bench.train import bench_train

    print(bench_train(args.iterations, args.overrides))


def _compare(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    from sparsevis.bench.compare import compare

    here = Path(__file__).resolve().parents[2]
    variants = []
    for spec in args.variant or [["current", str(here)]]:
        if len(spec) < 2:
            parser.error(f"--variant {' '.join(spec)}: give LABEL TREE [OVERRIDE ...]")
        tree = Path(spec[1])
        if not (tree / "sparsevis").is_dir():
            parser.error(f"--variant tree {str(tree)!r} holds no sparsevis/ package")
        variants.append((spec[0], tree, spec[2:]))
    if not (args.baseline / "sparsevis").is_dir():
        parser.error(f"--baseline {str(args.baseline)!r} holds no sparsevis/ package")
    print(compare(args.baseline, variants, args.frames, args.repeats, shlex.split(args.common)))


if __name__ == "__main__":
    main()
