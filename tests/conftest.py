"""Suite-wide set-up: headless rendering and torch before dm_control.

MUJOCO_GL must be chosen before mujoco/dm_control are imported (videos render through EGL
on the CPU here), and torch/torchrl are imported first (an EGL import-order crash is known
when triton loads after dm_control initialised EGL).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402
import torch  # noqa: E402,F401
import torchrl  # noqa: E402,F401


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """``--dist loadfile`` with the heaviest files first (tests/_scheduling.py)."""
    if config.getvalue("dist") != "loadfile":
        return None
    from _scheduling import HeaviestFileFirst

    return HeaviestFileFirst(config, log)
