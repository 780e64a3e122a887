"""Schema of the ``evaluate`` primary config (``conf/evaluate.yaml``) and of ``make_env``'s."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional

from omegaconf import MISSING

from .env import EnvConfig, InitNoiseConfig
from .options import group_options
from .rules import Relation, ruled
from .scenario import ScenarioConfig, StudyConfig
from .transforms import TransformsConfig


@dataclass
class PlotOptions:
    width: int = MISSING
    height: int = MISSING
    dpi: int = MISSING


@dataclass
class VideoOptions:
    scenarios: Optional[List[str]] = MISSING
    env_index: int = MISSING
    frame_every: int = ruled(ge=1, integer=True)  # control steps per frame
    fps: Optional[float] = MISSING
    width: int = MISSING  # px; the model's offscreen buffer bounds it (video.TrackingCamera)
    height: int = MISSING
    distance: float = MISSING
    azimuth: float = MISSING
    elevation: float = MISSING

    RELATIONS = (
        Relation(
            ("width", "height"),
            lambda width, height: width % 2 == 0 and height % 2 == 0,
            "{width}, {height}: H.264 (yuv420p) needs even sizes",
        ),
    )


#: ``policy.kind`` of evaluation's policy sources (``conf/policy/checkpoint.yaml``, ``scripted.yaml``).
POLICY_MODES = ("checkpoint", "scripted")


def _kind(policy: Any) -> Any:
    return policy.get("kind") if isinstance(policy, Mapping) else None


def _named_groups() -> dict:
    """What ``study=`` and ``scenario=`` may name (read from ``conf/`` when a message needs it)."""
    return {"studies": ", ".join(group_options("study")), "scenarios": ", ".join(group_options("scenario"))}


@dataclass
class EvaluateConfig:
    # The base of every scenario's env (a checkpoint's is merged under it): its relations are
    # checked on each scenario's env (ScenarioRunConfig, in evaluation.plan), not on this base alone.
    env: EnvConfig = field(default=MISSING, metadata={"relations": False})
    transforms: TransformsConfig = MISSING
    policy: Any = MISSING
    scenario: Optional[ScenarioConfig] = None
    study: Optional[StudyConfig] = None
    checkpoint: Optional[str] = MISSING
    only: Any = MISSING  # null, a scenario name or a list of them
    seed: int = ruled(ge=0, lt=2**31, integer=True)  # episode j is seeded seed + j
    batch_envs: int = ruled(ge=1, integer=True)
    stop_at_goal: bool = MISSING
    init_noise: Optional[InitNoiseConfig] = MISSING
    skip_s: float = MISSING
    out: Optional[str] = MISSING
    overwrite: bool = MISSING
    repetitions: Optional[int] = MISSING
    episode_length_s: Optional[float] = MISSING
    noise_std: Optional[float] = MISSING
    ablate: Any = MISSING  # null, a ray number or a list of them
    vx: Optional[float] = MISSING
    vy: Optional[float] = MISSING
    yaw_lead: Optional[float] = MISSING
    goal: Optional[str] = MISSING
    terrain_params: Optional[Dict[str, Any]] = MISSING
    plots: bool = MISSING
    plot_opts: PlotOptions = MISSING
    save_trajectories: bool = MISSING
    video: bool = MISSING
    video_opts: VideoOptions = MISSING

    RELATIONS = (
        Relation(
            ("policy",),
            lambda policy: _kind(policy) in POLICY_MODES,
            "policy={name!r} is not an evaluation policy; allowed: policy=checkpoint (with checkpoint=PATH) "
            "or policy=scripted",
            facts=lambda policy: {"name": policy.get("name", policy) if isinstance(policy, Mapping) else policy},
        ),
        # A checkpoint's env is evaluated with backend mujoco whatever it trained on (the same
        # Task); only env.backend on the command line or a scripted policy's env can ask for warp.
        Relation(
            ("env.backend",),
            lambda backend: backend == "mujoco",
            "{backend}: evaluation runs on the CPU env only (its records read each robot's MuJoCo state: "
            "fall causes, fore-foot positions, video); allowed: mujoco. A policy trained with "
            "env.backend=warp is evaluated there by default (the same task)",
        ),
        Relation(
            ("study", "scenario"),
            lambda study, scenario: (study is None) != (scenario is None),
            "give exactly one of study=NAME or scenario=NAME ({study.key} and {scenario.key} are {given}); "
            "studies: {studies}; scenarios: {scenarios}",
            facts=lambda study, scenario: {"given": "both null" if study is None else "both set", **_named_groups()},
        ),
    )


@dataclass
class ScenarioRunConfig:
    """What one scenario of an evaluation runs with (``evaluation.plan`` checks each): its env
    (the checkpoint's or the config's, with the scenario's overrides; its relations are checked
    here) and its sensor pipeline."""

    env: EnvConfig = MISSING
    transforms: TransformsConfig = MISSING

    RELATIONS = (
        Relation(
            ("transforms.ablation.rays", "env.sensor.n_rays"),
            lambda rays, n_rays: all(r <= n_rays for r in rays),
            "{rays} (the scenario's ablate, unless the command line set it) names rays {beyond} "
            "beyond the sensor's {n_rays}",
            facts=lambda rays, n_rays: {"beyond": [r for r in rays if r > n_rays]},
        ),
    )


@dataclass
class MakeEnvConfig:
    env: EnvConfig = MISSING
