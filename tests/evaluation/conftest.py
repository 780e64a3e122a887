"""Shared setup of the evaluation tests: headless rendering, import order, small configs."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco / dm_control are imported

import torch  # noqa: E402,F401  - torch/torchrl before dm_control (known import-order crash)
import torchrl  # noqa: E402,F401
import pytest  # noqa: E402

from sparsevis.evaluation.plan import compose_evaluate  # noqa: E402

from evaluation_helpers import SMALL  # noqa: E402,F401


@pytest.fixture
def evaluate_with(tmp_path):
    """``evaluate_with(*overrides)`` -> (result, out dir) of a run into a fresh directory."""
    from sparsevis.evaluation.runner import evaluate

    def run(*overrides: str, out=None):
        out = str(out or tmp_path / "out")
        overrides = [*overrides, f"out={out}"]
        cfg, choices = compose_evaluate(overrides)
        return evaluate(cfg, choices, overrides=overrides, log=lambda _msg: None), out

    return run
