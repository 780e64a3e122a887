"""The plan of an evaluation: everything decided before any rollout, every check of user
input included (an ``EvaluationError`` here leaves nothing written and nothing simulated).

``plan_evaluation`` resolves, in this order: the study (``study=`` or ``scenario=``, scenario
overrides, ``only=``), the policy and its base env / sensor configs, the output directory
(refused if it holds a result, unless ``overwrite=true``), every scenario's env config and
sensor pipeline, and the run options (batch size, video, plots, seed).
"""

from __future__ import annotations

import copy
import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from sparsevis.config import command_line_sets, command_line_values, merge_values, plain_config, typed_config
from sparsevis.evaluation import records as rec_mod
from sparsevis.run_lock import LOCK_FILE, RunDirBusy, RunDirLock
from sparsevis.evaluation.scenarios import (
    SCENARIO_KEYS,
    EvaluationError,
    Study,
    env_config,
    scenario_from_config,
    single_study,
    study_from_config,
    transforms_config,
)
from sparsevis.schema import EnvConfig, TransformsConfig, typed
from sparsevis.schema.env import InitNoiseConfig
from sparsevis.schema.evaluate import EvaluateConfig, ScenarioRunConfig

__all__ = [
    "compose_evaluate",
    "evaluate_settings",
    "resolve_study",
    "resolve_policy",
    "default_out",
    "check_out",
    "policy_name_of",
    "command_line_values",
    "Plan",
    "plan_evaluation",
    "MANIFEST",
]

MANIFEST = "evaluation.json"

# The test course, taken from the evaluation's own env (conf/env/paper.yaml) and never from a
# checkpoint: where the obstacles stand and the terrain kinds' ranges (the base of every
# scenario's terrain_params), the fall test, the spawn and the runaway limits. A checkpoint
# trained on a closer start (env.terrain.start_x) or under another fall test
# (+contacts=legged_gym) is then measured on the same course as every other; what it brings is
# what its policy reads and how it is simulated (robot, sensor, rates, observations).
# env.* on the command line still wins, e.g. env.terrain.start_x=[0.5,1.0].
TEST_COURSE_KEYS = ("terrain", "termination", "spawn_height", "runaway")


def compose_evaluate(overrides: Sequence[str] = ()):
    """``(cfg, choices)``: ``conf/evaluate.yaml`` composed with command-line style overrides,
    and Hydra's group choices (``choices["scenario"]``, ``choices["study"]``)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from sparsevis.config import config_dir

    def _compose():
        cfg = compose(config_name="evaluate", overrides=list(overrides), return_hydra_config=True)
        choices = dict(cfg.hydra.runtime.choices)
        with open_dict(cfg):
            del cfg["hydra"]
        return cfg, choices

    from omegaconf import open_dict

    if GlobalHydra.instance().is_initialized():
        return _compose()
    with initialize_config_dir(config_dir=config_dir(), version_base="1.3"):
        return _compose()


def evaluate_settings(cfg: Any) -> tuple[EvaluateConfig, dict]:
    """A composed ``evaluate`` config checked once: ``(its EvaluateConfig, its plain
    containers)``, the second for the manifest and as the base of the env and sensor configs;
    ``EvaluationError`` naming the first key the schema refuses (an inf or nan anywhere, a
    training policy, ``env.backend=warp``)."""
    try:
        return typed_config("evaluate", cfg), plain_config(cfg)
    except ValueError as err:
        raise EvaluationError(str(err)) from None


def resolve_study(settings: EvaluateConfig, choices: Mapping[str, Any]) -> Study:
    """The study to run: the ``study`` or ``scenario`` group chosen (names in ``choices``),
    with the top-level scenario overrides (``repetitions=``, ``noise_std=`` ...) applied and
    ``only=`` filtered."""
    from dataclasses import replace

    if settings.study is not None:  # exactly one of study and scenario: EvaluateConfig's relation
        study = study_from_config(str(choices.get("study") or "study"), settings.study)
    else:
        study = single_study(scenario_from_config(str(choices.get("scenario") or "scenario"), settings.scenario))
    overrides = {
        k: getattr(settings, k) for k in SCENARIO_KEYS if k != "label" and getattr(settings, k, None) is not None
    }
    if overrides:
        study = replace(study, scenarios=tuple(s.with_overrides(**overrides) for s in study.scenarios))
    only = settings.only
    if only:
        only = [only] if isinstance(only, str) else list(only)
        names = [s.name for s in study.scenarios]
        unknown = [n for n in only if n not in names]
        if unknown:
            raise EvaluationError(
                f"only={unknown} names no scenario of study {study.name!r}; its scenarios: {', '.join(names)}"
            )
        keep = set(only) | ({study.reference} if study.reference else set())
        study = replace(
            study,
            scenarios=tuple(s for s in study.scenarios if s.name in keep),
            rows=tuple(r for r in study.rows if r in keep),
            figures=tuple(f for f in study.figures if set(f.scenarios) <= keep),
        )
    return study


def policy_name_of(checkpoint: str) -> str:
    """``runs/r1/checkpoints/last.pt`` -> ``r1-last``; ``runs/r1`` -> ``r1``."""
    p = Path(checkpoint)
    if p.is_dir() or not p.suffix:
        return p.resolve().name if p.exists() else p.name
    parent = p.parent.name
    if parent == "checkpoints":
        parent = p.parent.parent.name
    return f"{parent}-{p.stem}" if parent else p.stem


def resolve_policy(settings: EvaluateConfig, plain: Mapping, overrides: Sequence[str] = ()):
    """(policy, base env config, base transforms config, policy name, info dict).

    ``policy=scripted``: the config's ``env`` and ``transforms``. ``policy=checkpoint``: the
    checkpoint's, its test course (``TEST_COURSE_KEYS``) replaced by the config's, with the
    command line's ``env.*`` overrides applied. ``settings`` and ``plain``: the evaluation's
    config (``evaluate_settings``).
    """
    if settings.policy.kind == "scripted":
        from sparsevis.evaluation.scripted import ScriptedPolicy

        env_cfg = copy.deepcopy(plain["env"])
        policy = ScriptedPolicy.from_config(settings.policy, env_cfg)  # its gait, gains and step: the schemas' rules
        transforms = copy.deepcopy(plain.get("transforms"))
        return policy, env_cfg, transforms, policy.name, {"policy": policy.name, "checkpoint": None}
    ckpt = settings.checkpoint
    if not ckpt:  # conf/evaluate.yaml's default (policy=checkpoint, checkpoint=null) composes
        raise EvaluationError(
            "policy=checkpoint needs checkpoint=PATH (a policy file or run directory); or run policy=scripted"
        )
    from sparsevis.policy import load_policy

    try:
        policy = load_policy(ckpt)
    except FileNotFoundError as err:
        raise EvaluationError(f"checkpoint not found: {err}") from err
    except (ValueError, KeyError, TypeError, RuntimeError) as err:
        raise EvaluationError(f"incompatible checkpoint {ckpt!r}: {err}") from err
    env_cfg = dataclasses.asdict(policy.env)  # upgraded on load: a policy saved before a key was added
    # Evaluated on the CPU env whatever backend it trained on (the same Task): the records read
    # each robot's MuJoCo state (plan_evaluation refuses env.backend=warp).
    env_cfg["backend"] = "mujoco"
    env_cfg.update({key: copy.deepcopy(plain["env"][key]) for key in TEST_COURSE_KEYS})
    env_update = command_line_values(plain, overrides, "env")
    if env_update:
        env_cfg = merge_values(env_cfg, env_update)
    info = {"policy": "checkpoint", "checkpoint": os.path.abspath(policy.path), "meta": dict(policy.meta)}
    return policy, env_cfg, copy.deepcopy(policy.transforms_cfg), policy_name_of(ckpt), info


def with_init_noise(env_base: Mapping, init_noise: InitNoiseConfig | None, overrides: Sequence[str]) -> dict:
    """The base env config with the evaluation's initial-state noise (``init_noise`` of
    conf/evaluate.yaml), unless it is null or the command line set ``env.init_noise``."""
    if init_noise is None or command_line_sets(overrides, "env", "init_noise"):
        return dict(env_base)
    return {**env_base, "init_noise": dataclasses.asdict(init_noise)}


def default_out(policy_name: str, study: Study, root: str = "runs/eval") -> str:
    return os.path.join(root, policy_name, study.name)


def lock_out(out: str) -> RunDirLock:
    """Take ``out``'s lock (creating ``out``), or refuse naming the evaluation that holds it."""
    if os.path.exists(out) and not os.path.isdir(out):
        raise EvaluationError(f"out={out!r} exists and is not a directory")
    try:
        return RunDirLock(out, "output", "wait for that evaluation to end, or choose another out=").acquire()
    except RunDirBusy as err:
        raise EvaluationError(f"out={out!r}: {err}") from None


def _remove_if_only_the_lock(out: str) -> None:
    """A refused evaluation leaves no output directory that only its lock made."""
    try:
        if os.listdir(out) == [LOCK_FILE]:
            os.remove(os.path.join(out, LOCK_FILE))
            os.rmdir(out)
    except OSError:
        pass


def check_out(out: str, overwrite: bool) -> None:
    """Refuse an existing, non-empty ``out`` unless ``overwrite``; clear our earlier files."""
    if not os.path.exists(out):
        return
    if not os.path.isdir(out):
        raise EvaluationError(f"out={out!r} exists and is not a directory")
    if set(os.listdir(out)) - {LOCK_FILE} and not overwrite:
        raise EvaluationError(
            f"out={out!r} already holds a result; pass overwrite=true to replace it or choose another out="
        )
    _clear_earlier_result(out)


def _clear_earlier_result(out: str) -> None:
    """Remove the files an earlier evaluation's manifest lists in ``out``, and its emptied
    scenario folders (anything else in ``out`` stays)."""
    manifest = os.path.join(out, MANIFEST)
    if not os.path.exists(manifest):
        return
    for rel in rec_mod.read_json(manifest).get("files", []):
        path = os.path.join(out, rel)
        if os.path.isfile(path):
            os.remove(path)
    scen = os.path.join(out, "scenarios")
    if os.path.isdir(scen):
        for d in os.listdir(scen):
            full = os.path.join(scen, d)
            if os.path.isdir(full) and not os.listdir(full):
                os.rmdir(full)


def _scenario_run(name: str, env_cfg: dict, transforms_cfg: dict) -> ScenarioRunConfig:
    """A scenario's configs as it runs, typed once: ``ScenarioRunConfig`` (the env's rules and
    relations, ablated rays the sensor has), with every env number finite, and its sensor
    pipeline built."""
    from sparsevis.transforms import sensor_pipeline

    try:
        run = typed(ScenarioRunConfig, {"env": env_cfg, "transforms": transforms_cfg})
        sensor_pipeline(run.transforms)
    except (ValueError, TypeError) as err:
        raise EvaluationError(f"scenario {name!r}: {err}") from err
    return run


def _scenario_configs(
    study: Study, env_base: Mapping, transforms_base, transforms_overrides, batch_envs: int
) -> dict[str, tuple[EnvConfig, TransformsConfig]]:
    """Scenario name -> (env config, transforms config) of each scenario of ``study``, checked
    and typed."""
    out = {}
    for s in study.scenarios:
        run = _scenario_run(
            s.name,
            env_config(s, env_base, min(batch_envs, s.repetitions)),
            transforms_config(s, transforms_base, transforms_overrides),
        )
        out[s.name] = (run.env, run.transforms)
    return out


@dataclass(frozen=True)
class Plan:
    """One evaluation, decided: what ``evaluate`` simulates and writes."""

    settings: EvaluateConfig  # the composed config, checked
    cfg: dict  # the same as plain containers (the manifest's config.yaml)
    overrides: tuple  # the command line it was composed with
    study: Study
    policy: Any
    policy_name: str
    info: dict  # the manifest's policy entries (policy, checkpoint, meta)
    out: str
    configs: dict  # scenario name -> (EnvConfig, TransformsConfig), typed once
    vopts: dict  # video options less scenarios and fps
    video_names: list
    fps_override: Any
    popts: dict
    lock: RunDirLock | None = None  # held on ``out`` until the evaluation ends (runner.evaluate)


def plan_evaluation(
    cfg: Mapping, choices: Mapping[str, Any], overrides: Sequence[str] = (), out: str | None = None
) -> Plan:
    """Every decision and check of ``evaluate`` (see the module docstring); raises
    ``EvaluationError`` for bad input. Writes nothing, simulates nothing."""
    settings, plain = evaluate_settings(cfg)
    study = resolve_study(settings, choices)
    policy, env_base, transforms_base, policy_name, info = resolve_policy(settings, plain, overrides)
    env_base = with_init_noise(env_base, settings.init_noise, overrides)
    out = out or settings.out or default_out(policy_name, study)
    lock = lock_out(out)  # one evaluation per output directory, before check_out may clear it
    try:
        return _plan_rest(
            settings, plain, overrides, study, policy, policy_name, info, env_base, transforms_base, out, lock
        )
    except BaseException:
        lock.release()
        _remove_if_only_the_lock(out)
        raise


def _plan_rest(
    settings, plain, overrides, study, policy, policy_name, info, env_base, transforms_base, out, lock
) -> "Plan":
    check_out(out, settings.overwrite)
    configs = _scenario_configs(
        study, env_base, transforms_base, command_line_values(plain, overrides, "transforms"), settings.batch_envs
    )
    vopts = dataclasses.asdict(settings.video_opts)
    video_names = vopts.pop("scenarios", None) or [study.scenarios[0].name]
    unknown = [n for n in video_names if n not in configs]
    if settings.video and unknown:
        raise EvaluationError(f"video_opts.scenarios={unknown} are not scenarios of this run")
    fps_override = vopts.pop("fps", None)
    return Plan(
        settings=settings,
        cfg=plain,
        overrides=tuple(overrides),
        study=study,
        policy=policy,
        policy_name=policy_name,
        info=info,
        out=out,
        configs=configs,
        vopts=vopts,
        video_names=video_names,
        fps_override=fps_override,
        popts=dataclasses.asdict(settings.plot_opts),
        lock=lock,
    )
