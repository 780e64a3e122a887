"""Does a refactor change behaviour?  Old and new commits run the same work, and their
outputs are compared (issue 15's acceptance: "no behaviour change").

Each commit is checked out into a temporary worktree and runs, from there:

- a fixed-seed training (``python -m sparsevis.train env.num_envs=8 collector.workers=1
  total_frames=20000 ...``): every non-timing column of ``train_log.csv`` and every tensor of
  ``checkpoints/last.pt``'s actor and critic must be equal;
- one evaluation per policy (``python -m sparsevis.evaluate checkpoint=<policy>
  study=<study> repetitions=<n>``): ``summary.csv``, ``table.md`` and every scenario's
  ``episodes.csv`` must be byte-identical.

    python scripts/behaviour_check.py OLD [--new HEAD] [--study table3] [--repetitions 3] \\
        [--policy anymal_b_delta ...] [--only stairs_v06 flat_vx05 ...] \\
        [--train-overrides +terrain_levels=legged_gym ...] --out DIR

Prints one line per comparison and exits 1 on any difference.  DIR must not exist yet
(nothing earlier is overwritten); the worktrees are removed at the end.
"""

from __future__ import annotations

import argparse
import csv
import filecmp
import os
import pathlib
import subprocess
import sys
import tempfile

REPO = pathlib.Path(__file__).resolve().parents[1]
# Columns that measure the machine, not the run.
TIMING = {"fps", "real_time_factor", "collect_s", "update_s", "wall_time_s"}


def _worktree(ref: str, parent: pathlib.Path) -> pathlib.Path:
    path = parent / ref.replace("/", "_")
    subprocess.run(["git", "-C", str(REPO), "worktree", "add", "-q", "--detach", str(path), ref], check=True)
    # The editable install maps sparsevis.conf and sparsevis.policies to the main checkout's
    # folders; these links make the worktree's own win on its PYTHONPATH.
    for name in ("conf", "policies"):
        link = path / "sparsevis" / name
        if not link.exists():
            link.symlink_to(pathlib.Path("..") / name)
    return path


def _run(tree: pathlib.Path, args: list[str]) -> None:
    env = {**os.environ, "PYTHONPATH": str(tree), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    print("  $", " ".join(args), flush=True)
    subprocess.run([sys.executable, "-m", *args], cwd=tree, env=env, check=True, stdout=subprocess.DEVNULL)


def _log_columns(path: pathlib.Path) -> dict[str, list[str]]:
    rows = list(csv.DictReader(path.open()))
    return {k: [r[k] for r in rows] for k in (rows[0] if rows else {}) if k not in TIMING}


def _same_training(a: pathlib.Path, b: pathlib.Path) -> list[str]:
    import torch

    diffs = []
    la, lb = _log_columns(a / "train_log.csv"), _log_columns(b / "train_log.csv")
    if la.keys() != lb.keys():
        diffs.append(f"train_log columns differ: {sorted(la.keys() ^ lb.keys())}")
    diffs += [f"train_log column {k} differs" for k in la.keys() & lb.keys() if la[k] != lb[k]]
    ca = torch.load(a / "checkpoints" / "last.pt", map_location="cpu", weights_only=False)
    cb = torch.load(b / "checkpoints" / "last.pt", map_location="cpu", weights_only=False)
    for part in ("actor", "critic"):
        ma, mb = ca["policy"][part], cb["policy"][part]
        if ma.keys() != mb.keys():
            diffs.append(f"last.pt {part} keys differ")
        diffs += [f"last.pt {part} tensor {k} differs" for k in ma.keys() & mb.keys() if not torch.equal(ma[k], mb[k])]
    return diffs


def _same_evaluation(a: pathlib.Path, b: pathlib.Path) -> tuple[int, list[str]]:
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.name in ("summary.csv", "table.md", "episodes.csv"))
    diffs = [f"{f} differs" for f in files if not (b / f).exists() or not filecmp.cmp(a / f, b / f, shallow=False)]
    missing = sorted(p.relative_to(b) for p in b.rglob("episodes.csv") if not (a / p.relative_to(b)).exists())
    return len(files), diffs + [f"{f} only in the new output" for f in missing]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("old", help="the commit before the change")
    parser.add_argument("--new", default="HEAD", help="the commit after it (default HEAD)")
    parser.add_argument("--study", default="table3")
    parser.add_argument("--repetitions", type=int, default=3)
    parser.add_argument("--policy", nargs="+", default=["anymal_b_delta"])
    parser.add_argument("--only", nargs="*", default=None, help="scenarios of the study to run (default all)")
    parser.add_argument("--frames", type=int, default=20000, help="frames of the fixed-seed training")
    parser.add_argument(
        "--train-overrides",
        nargs="*",
        default=[],
        help="more overrides of the training (e.g. +terrain_levels=legged_gym)",
    )
    parser.add_argument("--out", required=True, type=pathlib.Path)
    args = parser.parse_args(argv)
    if args.repetitions < 1 or args.frames < 1:
        parser.error(f"--repetitions={args.repetitions} and --frames={args.frames} must be >= 1")
    if args.out.exists():
        parser.error(f"--out={args.out} exists; choose a new directory (nothing is overwritten)")
    out = args.out.resolve()
    failures = []
    with tempfile.TemporaryDirectory(prefix="behaviour_check_") as tmp:
        trees = {}
        try:
            for tag, ref in (("old", args.old), ("new", args.new)):
                trees[tag] = tree = _worktree(ref, pathlib.Path(tmp))
                print(f"{tag}: {ref}", flush=True)
                _run(tree, ["sparsevis.train", "env.num_envs=8", "collector.workers=1", f"total_frames={args.frames}",
                            "progress=false", "seed=0", f"run_dir={out / tag / 'train'}", *args.train_overrides])  # fmt: skip
                for policy in args.policy:
                    only = [f"only=[{','.join(args.only)}]"] if args.only else []
                    _run(tree, ["sparsevis.evaluate", f"checkpoint={policy}", f"study={args.study}",
                                f"repetitions={args.repetitions}", "plots=false", "save_trajectories=false",
                                *only, f"out={out / tag / 'eval' / pathlib.Path(policy).name}"])  # fmt: skip
        finally:
            for tree in trees.values():
                subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)], check=False)
    diffs = _same_training(out / "old" / "train", out / "new" / "train")
    print(f"training ({args.frames} frames): " + ("identical" if not diffs else "; ".join(diffs)))
    failures += diffs
    for policy in args.policy:
        name = pathlib.Path(policy).name
        n, diffs = _same_evaluation(out / "old" / "eval" / name, out / "new" / "eval" / name)
        print(f"evaluation of {policy} ({args.study}, {n} files): " + ("identical" if not diffs else "; ".join(diffs)))
        failures += diffs
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
