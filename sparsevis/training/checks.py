"""Config checks of a training run: everything that can be wrong with a config fails here,
before any simulation (``check_config``); the collector's worker count (``resolve_workers``)
and the learner's device (``resolve_device``)."""

from __future__ import annotations

import importlib.util
import os
from dataclasses import asdict
from typing import Mapping

import torch  # noqa: F401  - before dm_control (see the notes on an EGL import-order crash)

from sparsevis.checkpoint import fork_checkpoint, last_checkpoint, load_checked
from sparsevis.curriculum import Curriculum, curriculum_from_config
from sparsevis.envs.factory import default_env_config
from sparsevis.policy import build_actor_critic, load_policy
from sparsevis.policy import observation_dims as policy_observation_dims
from sparsevis.run_config import ignored_in_training
from sparsevis.schema import TrainConfig
from sparsevis.transforms import sensor_pipeline


def check_config(cfg: Mapping) -> tuple[TrainConfig, Curriculum]:
    """Validate every group once; return the run's settings (the schema's dataclasses, what the
    training components take) and the curriculum positioned at its first stage."""
    # The schema (sparsevis/schema/train.py, env included: unknown, missing, mistyped keys, an
    # inf or nan anywhere, each field's range, the relations between them: minibatches that
    # divide the batch, a network policy, the device's name, ...); what follows needs more than
    # the config's values.
    from sparsevis.config import typed_config

    settings = typed_config("train", cfg)
    ignored = ignored_in_training(settings.env, default_env_config())
    if ignored:
        raise ValueError(
            f"{', '.join(ignored)} set, but training never reads env.task: the curriculum draws "
            "every episode's terrain and command (curriculum.stages.<stage>.terrain_probs and "
            "its command ranges); drop the override or set the curriculum's"
        )
    sensor_pipeline(settings.transforms)  # raises on bad clip/noise/ablation values
    check_backend(settings)
    resolve_device(settings)
    resolve_workers(settings)  # a count of robots each worker's share divides: TrainConfig's relation
    from sparsevis.envs.batched import N_ACTIONS

    build_actor_critic(settings.policy, observation_dims(settings), N_ACTIONS)
    curriculum = curriculum_from_config(asdict(settings.curriculum))
    if settings.stage is not None:
        curriculum.start_at(settings.stage, alone=True)
    resuming_from_last = settings.resume is not None and last_checkpoint(settings.resume).exists()
    if settings.init_from is not None and not resuming_from_last:  # last.pt holds a resumed run's weights
        try:  # a path or a shipped policy's name, resolved as make_learner will load it
            load_policy(settings.init_from)
        except FileNotFoundError as err:
            raise FileNotFoundError(f"init_from={settings.init_from!r}: {err}") from err
    if settings.fork_from is not None and not resuming_from_last:
        check_fork(settings)
    if settings.resume is not None and not os.path.exists(settings.resume):
        raise FileNotFoundError(f"resume={settings.resume!r} does not exist")
    start = last_checkpoint(settings.resume) if resuming_from_last else fork_checkpoint(settings.fork_from)
    check_budget(settings, start)
    return settings, curriculum


def observation_dims(settings: TrainConfig) -> dict[str, int]:
    """Width of each observation the run's env and sensor pipeline emit (``policy.observation_dims``)."""
    env = settings.env
    return policy_observation_dims(env.sensor.n_rays, env.privileged_obs, settings.transforms.history.frames)


def check_budget(settings: TrainConfig, start: os.PathLike | None) -> None:
    """A budget left to spend: a run continued from ``start`` (a resume's or a fork's
    ``last.pt``; None for a new run) whose frames or wall time already reach ``total_frames``
    or ``max_hours`` would stop before its first iteration, so it is refused naming both
    (``max_hours`` counts the whole wall time, a fork's parent's included)."""
    if start is None or not os.path.isfile(start):
        return
    counters = load_checked(start)["counters"]
    hours = counters["wall_time_s"] / 3600.0
    if settings.max_hours is not None and hours >= settings.max_hours:
        raise ValueError(
            f"max_hours={settings.max_hours} is already spent: {start} has trained {hours:.2f} h "
            "(max_hours counts the run's whole wall time); give a larger max_hours"
        )
    if settings.total_frames is not None and counters["frames"] >= settings.total_frames:
        raise ValueError(
            f"total_frames={settings.total_frames} is already reached: {start} has trained "
            f"{counters['frames']} frames; give a larger total_frames"
        )


def check_fork(settings: TrainConfig) -> None:
    """``fork_from=``: a training checkpoint (``last.pt``, or a run directory holding one) of
    as many robots, and no ``init_from`` beside it (the fork's weights are the checkpoint's)."""
    if settings.init_from is not None:
        raise ValueError(
            f"fork_from={settings.fork_from!r} and init_from={settings.init_from!r}: a fork starts from the "
            "checkpoint's weights; give one of them"
        )
    path = fork_checkpoint(settings.fork_from)
    if not path.is_file():
        raise FileNotFoundError(f"fork_from={settings.fork_from!r}: no training checkpoint at {str(path)!r}")
    ckpt = load_checked(path)
    if "optimizer" not in ckpt:
        raise ValueError(
            f"fork_from={settings.fork_from!r} is a policy file, not a run's last.pt; start from its weights with init_from="
        )
    saved_envs = ckpt["config"]["env"]["num_envs"]
    if saved_envs != settings.env.num_envs:
        raise ValueError(
            f"fork_from={settings.fork_from!r} trained {saved_envs} robots, env.num_envs={settings.env.num_envs}: "
            "a fork keeps each robot's terrain levels; give the same count"
        )


def check_backend(settings: TrainConfig) -> None:
    """``env.backend=warp`` needs its optional extra, refused here, not at the env's build
    (which comes after the run directory is written). What the Warp env cannot do yet
    (privileged observations, a Ray collector, ...) are TrainConfig's relations."""
    if settings.env.backend != "warp":
        return
    if importlib.util.find_spec("mujoco_warp") is None or importlib.util.find_spec("warp") is None:
        raise ValueError(
            "env.backend=warp needs the optional extra: pip install -e '.[warp]' (mujoco-warp 4.0.x and warp-lang)"
        )


def resolve_device(settings: TrainConfig) -> torch.device:
    """``device`` (cpu, cuda or cuda:N: the schema's relation) as a torch device; raises before
    any work where this machine or the env backend cannot run it (``cuda`` on a CPU build of
    torch, ``cuda`` with the C MuJoCo env: after the machine, so a CPU build says so first)."""
    value = settings.device
    device = torch.device(value)
    if device.type == "cpu":
        return device
    if not torch.cuda.is_available():
        why = (
            "a CPU build"
            if torch.version.cuda is None
            else f"built for CUDA {torch.version.cuda}, but no GPU is visible"
        )
        raise ValueError(
            f"device={value!r}, but this torch {torch.__version__} is {why}; "
            "use device=cpu or a CUDA build of torch on a GPU machine"
        )
    if device.index is not None and device.index >= torch.cuda.device_count():
        raise ValueError(
            f"device={value!r}: this machine has {torch.cuda.device_count()} CUDA device(s); "
            f"allowed: cuda:0 .. cuda:{torch.cuda.device_count() - 1}"
        )
    if settings.env.backend != "warp":
        # The C MuJoCo env steps on the CPU cores (one process per worker); its batches would
        # cross to the GPU every step for an MLP that is small at 100 robots.
        raise ValueError(
            f"device={value!r} with env.backend={settings.env.backend!r}: the CPU env "
            "trains on the CPU; device=cuda needs env.backend=warp"
        )
    return device


def resolve_workers(settings: TrainConfig) -> int:
    """The collector's worker count of a checked train config (its relations refuse a count
    that is no integer >= 1, does not divide ``env.num_envs`` or is more than one with the Warp
    env)."""
    workers, num_envs = settings.collector.workers, settings.env.num_envs
    if settings.env.backend == "warp":
        # One process steps every world on the device (1 or auto: TrainConfig's relation): more
        # workers would split the batch that the device is there to step at once.
        return 1
    if workers == "auto":
        workers = max(1, min(usable_cores(), num_envs))
        while num_envs % workers:
            workers -= 1
    return workers


def usable_cores() -> int:
    """CPU cores this process may run on (the affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)
