"""``python -m sparsevis.demo``: the shipped policy at work, in a couple of minutes.

Evaluates the best shipped policy (:data:`DEMO_POLICY`, under ``policies/``) on four
Table III tasks (``conf/study/demo.yaml``: flat ground at +0.5 and -0.5 m/s, a ramp and
stairs at 0.6 m/s) and on stairs with 2-5 cm risers, with :data:`DEMO_REPETITIONS`
repetitions each, and writes what ``python -m sparsevis.evaluate`` writes -- the table
(``table.md``), per-episode CSV/JSON, plots and an MP4 of backward walking and of the low
stairs -- into a new directory ``runs/demo/<date>``
(nothing earlier is overwritten).

Any ``sparsevis.evaluate`` override replaces the demo's choice of that key::

    python -m sparsevis.demo scenario=flat_vx05 repetitions=3
    python -m sparsevis.demo checkpoint=runs/my_run video=false
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; before mujoco is imported

import torch  # noqa: E402,F401  - torch/torchrl before dm_control (import-order crash)
import torchrl  # noqa: E402,F401

#: The shipped policy the demo shows (a name of ``sparsevis.policy.shipped_policies()``).
DEMO_POLICY = "anymal_b_delta"
DEMO_STUDY = "demo"
DEMO_REPETITIONS = 5
DEMO_VIDEOS = "[flat_vxm05,stairs_low_v06]"


def demo_overrides(argv: list[str], now: float | None = None) -> list[str]:
    """The evaluate overrides of a demo run: the demo's defaults, each replaced by an
    ``argv`` override of the same key."""
    stamp = time.strftime("%Y-%m-%d_%H-%M-%S", time.localtime(now))
    defaults = {
        "checkpoint": DEMO_POLICY,
        "study": DEMO_STUDY,
        "repetitions": str(DEMO_REPETITIONS),
        "video": "true",
        "video_opts.scenarios": DEMO_VIDEOS,
        "out": f"runs/demo/{stamp}",
    }
    given = {arg.split("=", 1)[0].lstrip("+~") for arg in argv if "=" in arg}
    if "scenario" in given:  # one scenario instead of the demo's study, filmed
        given |= {"study", "video_opts.scenarios"}
    return [f"{k}={v}" for k, v in defaults.items() if k not in given] + list(argv)


def main(argv: list[str] | None = None) -> dict:
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from sparsevis.evaluation.plan import compose_evaluate
    from sparsevis.evaluation.runner import evaluate
    from sparsevis.evaluation.scenarios import EvaluationError

    overrides = demo_overrides(list(sys.argv[1:] if argv is None else argv))
    try:
        cfg, choices = compose_evaluate(overrides)  # a bad name or key fails here
        result = evaluate(cfg, choices, overrides=overrides, out=cfg.out)
    except (EvaluationError, HydraException, OmegaConfBaseException) as err:
        print(f"sparsevis.demo: error: {err}", file=sys.stderr)
        sys.exit(2)
    print(result["table"])
    print(f"\nresults, plots and video: {cfg.out}/")
    return result


if __name__ == "__main__":
    main()
