"""The files of an evaluation: records, CSV / JSON, trajectories, video, plots, the table
and the manifest (the layout is in ``runner``'s docstring).

``OutputFiles`` collects every path it is told of, in the order written: the manifest
(``evaluation.json``) lists them so that ``overwrite=true`` removes exactly these.
"""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any, Mapping

import numpy as np
from omegaconf import OmegaConf

from sparsevis.evaluation import records as rec_mod
from sparsevis.evaluation.plan import MANIFEST, Plan
from sparsevis.evaluation.scenarios import Scenario
from sparsevis.provenance import git_commit
from sparsevis.schema import EnvConfig, TransformsConfig


class OutputFiles:
    """``out`` (created) and the files written into it, relative to it."""

    def __init__(self, out: str):
        self.out = out
        os.makedirs(out, exist_ok=True)
        self.files: list[str] = []

    def rel(self, path: str) -> str:
        r = os.path.relpath(path, self.out)
        self.files.append(r)
        return r


def _write_yaml(path: str, data: Any) -> None:
    with open(path, "w") as f:
        f.write(OmegaConf.to_yaml(OmegaConf.create(data)))


def write_config(files: OutputFiles, cfg_plain: Mapping) -> None:
    _write_yaml(os.path.join(files.out, "config.yaml"), cfg_plain)
    files.rel(os.path.join(files.out, "config.yaml"))


def scenario_dir(files: OutputFiles, s: Scenario) -> str:
    return os.path.join(files.out, "scenarios", s.name)


def write_scenario_configs(files: OutputFiles, s: Scenario, ecfg: EnvConfig, tcfg: TransformsConfig) -> None:
    """The exact env and transforms configs a scenario simulates (written before its rollouts)."""
    sdir = scenario_dir(files, s)
    os.makedirs(sdir, exist_ok=True)
    for name, data in (("env.yaml", ecfg), ("transforms.yaml", tcfg)):
        _write_yaml(os.path.join(sdir, name), dataclasses.asdict(data))
        files.rel(os.path.join(sdir, name))


def _save_trajectories(path: str, eps) -> None:
    np.savez_compressed(
        path,
        control_dt=eps.control_dt,
        lengths=eps.lengths,
        seeds=eps.seeds,
        success=eps.success,
        fell=eps.fell,
        diverged=eps.diverged,
        proprio=eps.proprio,
        base_pos=eps.base_pos,
        fore_foot_x=eps.fore_foot_x,
        start_pos=eps.start_pos,
        command=eps.command,
        goal_x=eps.goal_x,
        start_x=eps.start_x,
    )


def write_scenario(files: OutputFiles, plan: Plan, s: Scenario, eps, recorder) -> dict:
    """A scenario's episode records, trajectories, video and plots; returns its summary row."""
    from sparsevis.evaluation import plots
    from sparsevis.evaluation.video import write_mp4

    sdir = scenario_dir(files, s)
    recs, per_term, yaw_rate = rec_mod.episode_records(s, eps, skip_s=plan.settings.skip_s)
    summary = rec_mod.scenario_summary(s, recs, per_term, yaw_rate)
    rec_mod.write_csv(os.path.join(sdir, "episodes.csv"), recs)
    rec_mod.write_json(os.path.join(sdir, "episodes.json"), recs)
    files.rel(os.path.join(sdir, "episodes.csv"))
    files.rel(os.path.join(sdir, "episodes.json"))
    if plan.settings.save_trajectories:
        _save_trajectories(os.path.join(sdir, "trajectories.npz"), eps)
        files.rel(os.path.join(sdir, "trajectories.npz"))
    if recorder is not None and recorder.frames:
        fps = plan.fps_override or 1.0 / (recorder.frame_every * eps.control_dt)
        write_mp4(os.path.join(sdir, "video.mp4"), recorder.frames, fps)
        files.rel(os.path.join(sdir, "video.mp4"))
    if plan.settings.plots:
        popts = plan.popts
        t_reach = summary["t_reach_mean_s"]
        plots.plot_velocities(
            [plots.velocity_series(s.label, eps, t_reach)], os.path.join(sdir, "velocities.png"), title=s.label, **popts
        )
        files.rel(os.path.join(sdir, "velocities.png"))
        if eps.n_episodes and eps.lengths[0] > 0:
            tr0 = (
                rec_mod.reach_time(eps.fore_foot_x[0], eps.start_x[0], eps.control_dt, int(eps.lengths[0]))
                if s.terrain != "flat"
                else None
            )
            plots.plot_joints(eps, 0, os.path.join(sdir, "joints.png"), t_reach=tr0, label=s.label, **popts)
            files.rel(os.path.join(sdir, "joints.png"))
    return summary


def write_study(
    files: OutputFiles, plan: Plan, summaries: dict[str, dict], episodes_of: Mapping[str, Any]
) -> tuple[list[dict], str]:
    """The reference ratios, ``summary.csv``, ``table.md``, the success bars and the study's
    figures; returns ``(rows, table)``."""
    from sparsevis.evaluation import plots, tables

    study, out, popts = plan.study, files.out, plan.popts
    if study.reference is not None:
        ref = summaries[study.reference]
        for name, row in summaries.items():
            rec_mod.add_ratios(row, ref)

    rows = list(summaries.values())
    rec_mod.write_csv(os.path.join(out, "summary.csv"), rows)
    files.rel(os.path.join(out, "summary.csv"))
    counts = sorted({s.repetitions for s in study.scenarios})
    reps = str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
    notes = [
        f"Policy: {plan.policy_name}; {reps} episodes per task, seed {plan.settings.seed}, deterministic actions "
        "(the distribution's mean).",
        f"Error statistics pooled over every control step after the first {plan.settings.skip_s:g} s of every "
        "episode until it ended (fall, time limit or goal reached); MSE, mean ± std (ddof 0). "
        "See sparsevis/evaluation/metrics.py.",
    ]
    if study.reference is not None:
        notes.append(f"Ratios to the noiseless reference row {study.reference!r}.")
    table = tables.study_table(study, summaries, notes=notes)
    with open(os.path.join(out, "table.md"), "w") as f:
        f.write(table)
    files.rel(os.path.join(out, "table.md"))
    if plan.settings.plots:
        shown = [summaries[n] for n in (s.name for s in study.scenarios)]
        plots.plot_success_bars(
            [r["label"] if not r.get("base") else f"{r['label']} [{r['ablate']}]" for r in shown],
            [r["success_rate"] for r in shown],
            os.path.join(out, "success.png"),
            title=study.title,
            **popts,
        )
        files.rel(os.path.join(out, "success.png"))
        for fig in study.figures:
            path = os.path.join(out, f"{fig.name}.png")
            if fig.kind == "velocities":
                series = [
                    plots.velocity_series(study.scenario(n).label, episodes_of[n], summaries[n]["t_reach_mean_s"])
                    for n in fig.scenarios
                ]
                plots.plot_velocities(series, path, **popts)
            else:
                n = fig.scenarios[0]
                eps = episodes_of[n]
                tr = rec_mod.reach_time(eps.fore_foot_x[0], eps.start_x[0], eps.control_dt, int(eps.lengths[0]))
                plots.plot_joints(eps, 0, path, t_reach=tr, label=study.scenario(n).label, **popts)
            files.rel(path)
    return rows, table


def write_manifest(files: OutputFiles, plan: Plan, rows: list[dict], t_start: float) -> dict:
    """``summary.json`` and ``evaluation.json`` (what ran, and every file written); returns
    the manifest."""
    study, overrides = plan.study, plan.overrides
    manifest = {
        **plan.info,
        "policy_name": plan.policy_name,
        "study": study.name,
        "layout": study.layout,
        "title": study.title,
        "scenarios": [s.as_dict() for s in study.scenarios],
        "seed": plan.settings.seed,
        "overrides": list(overrides),
        "commit": git_commit(),
        "wall_time_s": time.time() - t_start,
        "files": files.files + ["summary.json", MANIFEST],
    }
    rec_mod.write_json(
        os.path.join(files.out, "summary.json"),
        {
            "study": study.name,
            "layout": study.layout,
            "policy": plan.policy_name,
            "overrides": list(overrides),
            "rows": rows,
        },
    )
    rec_mod.write_json(os.path.join(files.out, MANIFEST), manifest)
    return manifest
