"""``python -m sparsevis.evaluate``: evaluate a policy on the paper's scenarios and studies.

Examples::

    python -m sparsevis.evaluate checkpoint=runs/r1/policy.pt study=table3
    python -m sparsevis.evaluate checkpoint=runs/r1 scenario=stairs_v06 video=true
    python -m sparsevis.evaluate policy=scripted scenario=flat_vx05 repetitions=3 episode_length_s=2
    python -m sparsevis.evaluate -m checkpoint=... scenario=stairs_v06 transforms.noise.std=0.01,0.03
    python -m sparsevis.evaluation.gather runs/eval/multirun/<date>

Actions are the policy's mean (deterministic); everything is seeded (``seed=``). The
config is ``conf/evaluate.yaml``; the work is ``sparsevis.evaluation.runner.evaluate``.
A bad scenario/study name, checkpoint or an existing output stops the run with a message
(exit status 2) before any simulation.
"""

from __future__ import annotations

import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; before mujoco is imported
if __name__ == "__main__":
    from sparsevis.interrupt import exit_on_interrupt

    exit_on_interrupt("sparsevis.evaluate", "(the scenarios already finished stay in their folders)")

import torch  # noqa: E402,F401  - torch/torchrl before dm_control (import-order crash)
import torchrl  # noqa: E402,F401
import hydra  # noqa: E402
from omegaconf import DictConfig, OmegaConf  # noqa: E402

from sparsevis.schema import register_configs  # noqa: E402

register_configs()  # the schemas conf/evaluate.yaml names, before @hydra.main composes it
if not OmegaConf.has_resolver("sv_or"):  # hydra.sweep.dir: out= if given
    OmegaConf.register_new_resolver("sv_or", lambda value, default: default if value is None else value)


def _hydra_context() -> tuple[dict, list[str], str | None]:
    """(group choices, command-line task overrides, multirun job output dir or None)."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get()
    task = list(hc.overrides.task)
    job_dir = hc.runtime.output_dir if hc.mode == RunMode.MULTIRUN else None
    return dict(hc.runtime.choices), task, job_dir


@hydra.main(config_path="pkg://sparsevis.conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from sparsevis.evaluation.runner import evaluate
    from sparsevis.evaluation.scenarios import EvaluationError
    from sparsevis.interrupt import exits_if_interrupted, imports_done

    imports_done()  # a start-up interrupt from here on raises SystemExit (clean-up runs)
    choices, overrides, job_dir = _hydra_context()
    out = job_dir if job_dir is not None else cfg.out  # a sweep's job: below the sweep's root (out=)
    try:
        with exits_if_interrupted():
            result = evaluate(cfg, choices, overrides=overrides, out=out)
    except EvaluationError as err:
        print(f"sparsevis.evaluate: error: {err}", file=sys.stderr)
        sys.exit(2)
    print(result["table"])


USAGE = """\
usage: python -m sparsevis.evaluate checkpoint=POLICY (study=NAME | scenario=NAME) [key=value ...]

  checkpoint=POLICY   a shipped policy's name, a policy file or a run directory
  study=NAME          table3 | table4 | table5 | risers  (conf/study/)
  scenario=NAME       one scenario of conf/scenario/, e.g. stairs_v06
  policy=scripted     the scripted baseline instead of a checkpoint
  repetitions=N  batch_envs=N  seed=S  video=true  out=DIR (default runs/eval/...)  overwrite=true

Config groups (group=option; +group=option for an optional one):
{groups}

python -m sparsevis.evaluate --cfg job [key=value ...] prints the composed config.
"""


if __name__ == "__main__":
    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        from sparsevis.schema.options import group_listing

        print(USAGE.format(groups=group_listing()))
        sys.exit(0)
    main()
