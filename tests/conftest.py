"""Suite-wide set-up: headless rendering and torch before dm_control.

MUJOCO_GL must be chosen before mujoco/dm_control are imported (videos render through EGL
on the CPU here), and torch/torchrl are imported first (an EGL import-order crash is known
when triton loads after dm_control initialised EGL).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import torch  # noqa: E402,F401
import torchrl  # noqa: E402,F401
