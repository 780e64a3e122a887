"""Which code produced a result: the one git helper that training and evaluation share."""

from __future__ import annotations

import subprocess
from pathlib import Path

__all__ = ["git_commit"]


def git_commit() -> str | None:
    """The full commit hash of the checkout this package runs from, or None outside git.

    Full rather than short: a short hash can become ambiguous as the history grows, and a
    saved checkpoint or manifest must name its code for good. None (JSON null) rather than a
    placeholder string, so that a reader cannot mistake it for a hash.
    """
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=Path(__file__).parent, timeout=5
        )
    except (OSError, subprocess.SubprocessError):  # no git, or it hangs: provenance only
        return None
    commit = out.stdout.strip()
    return commit if out.returncode == 0 and commit else None
