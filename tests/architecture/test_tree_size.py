"""The tracked tree stays small (issue 28): a GPU machine copies the working tree with a 64 MiB
limit per call and every clone carries it, so the files git tracks sum to at most 16 MB (A/B
checkpoints, per-episode records and generated evaluations stay out: .gitignore)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
LIMIT_BYTES = 16_000_000


def _tracked() -> list[Path]:
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout
    return [REPO / name for name in out.decode().split("\0") if name]


def test_the_tracked_files_sum_to_at_most_16_mb():
    sizes = {p: p.stat().st_size for p in _tracked() if p.is_file()}
    total = sum(sizes.values())
    largest = sorted(sizes.items(), key=lambda kv: -kv[1])[:5]
    assert total <= LIMIT_BYTES, f"{total / 1e6:.1f} MB tracked; largest: " + ", ".join(
        f"{p.relative_to(REPO)} {s / 1e6:.1f} MB" for p, s in largest
    )


def test_the_stairs_line_can_resume_from_a_clone():
    tracked = {p.relative_to(REPO).as_posix() for p in _tracked()}
    line = "results/training/ab_revisit/revisit"
    assert {f"{line}/checkpoints/last.pt", f"{line}/config.yaml", f"{line}/train_log.csv"} <= tracked
