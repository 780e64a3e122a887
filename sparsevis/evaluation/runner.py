"""The evaluation run: plan, simulation, files. ``sparsevis.evaluate`` is its Hydra front.

``evaluate`` puts three modules together: ``plan`` (every decision and check, before any
simulation), ``run`` (the rollouts of one scenario) and ``write`` (records, CSV / JSON,
trajectories, plots, the table and the manifest).

Order of work (everything that can fail on user input fails before any simulation):

1. the study (``study=``) or single scenario (``scenario=``) is resolved and validated,
   scenario overrides (``repetitions=``, ``noise_std=`` ...) applied, ``only=`` filtered;
2. the policy: ``policy=checkpoint`` loads ``checkpoint=`` (``FileNotFoundError`` /
   ``ValueError`` of ``sparsevis.policy.load_policy`` become an ``EvaluationError``);
   ``policy=scripted`` builds a ``ScriptedPolicy`` and uses the config's own ``env``
   (``conf/env/paper.yaml``) and the paper's sensor defaults;
3. the output directory: refused if it exists and is not empty, unless ``overwrite=true``;
4. every scenario's env config is validated and its sensor pipeline built;
5. simulation, scenario by scenario, then records, summaries, tables, plots, video.

Output layout (``out``)::

    evaluation.json        what ran: policy, checkpoint, meta, seed, study, scenarios, files
    config.yaml            the composed evaluate config
    summary.csv / .json    one row per scenario (records.scenario_summary)
    table.md               the study's table in the paper's layout (tables.py)
    success.png            success rates of the scenarios (bar chart)
    <figure name>.png      the study's figures (conf/study: figures)
    scenarios/<name>/
        episodes.csv / .json   one record per episode (records.episode_records)
        env.yaml, transforms.yaml  the exact configs simulated
        trajectories.npz       time series (proprio, base_pos, fore_foot_x, lengths, ...)
        velocities.png         Fig. 7-style bands of this scenario
        joints.png             Fig. 8-style joints of its first episode
        video.mp4              with video=true (first scenario, or video_opts.scenarios)
"""

from __future__ import annotations

import time
from typing import Any, Callable, Mapping, Sequence

from sparsevis.evaluation.plan import plan_evaluation
from sparsevis.evaluation.run import run_row
from sparsevis.evaluation.write import (
    OutputFiles,
    write_config,
    write_manifest,
    write_scenario,
    write_scenario_configs,
    write_study,
)

__all__ = ["evaluate"]


def evaluate(
    cfg: Mapping,
    choices: Mapping[str, Any],
    *,
    overrides: Sequence[str] = (),
    out: str | None = None,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Run an evaluation from a composed ``conf/evaluate.yaml`` config, its group ``choices``
    and the command-line ``overrides`` it was composed with (``compose_evaluate``); returns
    ``{"out", "summaries", "files", "table"}``. Raises ``EvaluationError`` before any
    simulation for bad input.

    Sensor config of a scenario: the base (checkpoint's, or ``cfg.transforms`` for
    ``policy=scripted``), then the scenario's noise and ablation, then the command line's
    ``transforms.*`` values (so ``transforms.noise.std=0.03`` wins over the scenario)."""
    # Imported up front, as before the split: a missing plotting or video dependency still
    # fails before any work, and the modules load in the order they always did.
    from sparsevis.evaluation import plots, rollout, tables, video  # noqa: F401

    plan = plan_evaluation(cfg, choices, overrides, out)
    try:
        return _run_plan(plan, log)
    finally:
        plan.lock.release()


def _run_plan(plan, log: Callable[[str], None]) -> dict[str, Any]:
    from sparsevis.evaluation import tables

    study = plan.study
    files = OutputFiles(plan.out)
    write_config(files, plan.cfg)

    summaries: dict[str, dict] = {}
    episodes_of: dict[str, Any] = {}  # kept only for the study's figures (memory)
    figure_names = {n for fig in study.figures for n in fig.scenarios} if plan.settings.plots else set()
    t_start = time.time()
    for s in study.scenarios:
        ecfg, tcfg = plan.configs[s.name]
        write_scenario_configs(files, s, ecfg, tcfg)
        t0 = time.time()
        eps, recorder = run_row(plan, s)
        if s.name in figure_names:
            episodes_of[s.name] = eps
        summaries[s.name] = write_scenario(files, plan, s, eps, recorder)
        r = summaries[s.name]
        log(
            f"[{s.name}] {r['episodes']} episodes, success {tables.format_rate(r['success_rate'])}, "
            f"falls {tables.format_rate(r['fall_rate'])}"
            f"{' (' + r['fall_causes'] + ')' if r['fall_causes'] else ''} ({time.time() - t0:.1f} s)"
        )

    rows, table = write_study(files, plan, summaries, episodes_of)
    manifest = write_manifest(files, plan, rows, t_start)
    log(f"wrote {plan.out}/table.md")
    return {"out": plan.out, "summaries": summaries, "files": manifest["files"], "table": table}
