"""PPO through the paper's curriculum: ``python -m sparsevis.train [key=value ...]``.

Read top to bottom: config checks, then the pieces (env factory, actor-critic, PPO loss,
GAE, optimiser, curriculum), then the loop. Every hyper-parameter is named where it is used
and set in ``conf/`` (``conf/train.yaml`` and its groups).

One iteration: collect ``algo.rollout_steps`` control steps from every environment with
torchrl's collector (``MultiSyncCollector`` over one batched env per CPU core), then
GAE, ``algo.epochs`` epochs of ``algo.minibatches`` minibatches of ``ClipPPOLoss``, then
the std floor, the observation statistics, the curriculum's stage test and the logs.

Stage advancement (Sec. II-C-3): the first policy whose noise (action std averaged over
the action dimensions) reaches ``curriculum.min_policy_noise`` ends the stage; it is saved
as ``checkpoints/stage_<name>.pt`` (a policy file) and the next stage starts from it.

Run directory (``run_dir``, or ``resume``): ``config.yaml`` (resolved), ``train_log.csv``
(one row per iteration: frames, stage, episode_return, policy_loss, policy_noise, ...),
``checkpoints/last.pt`` (everything needed to continue: networks with the observation
normaliser, optimiser, curriculum, counters, RNG states, every robot's terrain levels),
``checkpoints/stage_*.pt``.
Checkpoints are written atomically and carry a checksum (``sparsevis/checkpoint.py``).
``resume=<run_dir>`` continues from ``last.pt`` with the run's own ``config.yaml`` (the
command line may change only ``RESUME_SETTINGS``: budget, checkpointing, progress,
collector, logger; any other key it changes is refused by name): the networks, optimiser,
curriculum, counters and the learner's RNG states continue exactly; the environments start
new episodes (their mid-episode state is not saved) at the terrain levels of the last batch
(robot i at robot i's), their workers seeded from ``seed`` and the iteration
(``sparsevis/seeding.py``). A run directory without ``last.pt`` (killed before
its first checkpoint) resumes from its ``config.yaml``, i.e. starts over; ``overwrite=true``
replaces a run instead.

SIGINT / SIGTERM (``sparsevis/interrupt.py``): the iteration in flight finishes, ``last.pt``
is written, and ``python -m sparsevis.train`` prints ``stopped at N frames; continue with:
python -m sparsevis.train resume=DIR`` and exits 130 / 143. A second signal abandons the
iteration (the last checkpoint stays).
"""

from __future__ import annotations

import csv
import functools
import math
import os
import random
import time
from pathlib import Path
from typing import Mapping, Sequence

if __name__ == "__main__":  # training renders nothing: no GL backend, no GLFW warning without a display
    os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import torch  # noqa: E402  - before dm_control (see the notes on an EGL import-order crash)
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs import Compose, RewardSum, StepCounter, TransformedEnv
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from sparsevis.band_log import BAND_COLUMNS, success_by_band
from sparsevis.config import check_finite, to_container
from sparsevis.curriculum import Curriculum, curriculum_from_config
from sparsevis.envs.factory import default_env_config, make_env, validate_env_config
from sparsevis.envs.terrain import TERRAIN_KINDS, TRAINING_TERRAINS
from sparsevis.envs.terrain_levels import levels_checkpoint, levels_from_checkpoint, levels_slice
from sparsevis.checkpoint import load_checked, remove_stale_temporaries, save_checked, with_checksum
from sparsevis.interrupt import StopRequest, ignore_interrupts
from sparsevis.policy import (action_std_parameter, build_actor_critic, env_observation_dims,
                              load_policy, policy_noise, policy_payload)
from sparsevis.provenance import git_commit
from sparsevis.run_config import RESUME_SETTINGS, ResumeConflict, describe_conflicts, ignored_in_training, resume_conflicts
from sparsevis.seeding import rng_state, seed_everything, seeded_call, set_rng_state, worker_seed
from sparsevis.transforms import sensor_pipeline

# The log splits falls by the training terrains (an obstacle's falls are otherwise lost in
# the flat-ground majority).
LOG_COLUMNS = ("iteration", "frames", "stage", "stage_frames", "episode_return", "episode_length",
               "falls_per_1k_steps", "success_rate", "policy_loss", "value_loss", "entropy_loss",
               "policy_noise", "fps", "real_time_factor", "collect_s", "update_s", "wall_time_s",
               *(f"reward_{k}" for k in ("torque", "joint_velocity", "orientation", "velocity", "heading")),
               *(f"falls_per_1k_steps_{k}" for k in TRAINING_TERRAINS),
               *(f"terrain_level_{k}" for k in TRAINING_TERRAINS if k != "flat"),
               # added later (appended: older logs are rewritten under this header on resume)
               "reward_collision", *BAND_COLUMNS, "reward_feet_air_time")
REWARD_LOG_TERMS = ("torque", "joint_velocity", "orientation", "velocity", "heading", "collision",
                    "feet_air_time")

if not OmegaConf.has_resolver("sv_run_dir"):
    # hydra.run.dir: the run to resume if given, else run_dir.
    OmegaConf.register_new_resolver("sv_run_dir", lambda resume, run_dir: resume or run_dir)


# --------------------------------------------------------------------------------------
# checks: everything that can be wrong with a config fails here, before any simulation
# --------------------------------------------------------------------------------------
def check_config(cfg: Mapping) -> Curriculum:
    """Validate every group; return the curriculum positioned at its first stage."""
    # inf/nan anywhere (algo.lr=inf, max_hours=nan, ...) first, then the schema (sparsevis/schema/
    # train.py: unknown, missing, mistyped keys); what follows are the domain rules.
    from sparsevis.config import check_config_schema

    check_config_schema("train", cfg)
    validate_env_config(cfg["env"])
    ignored = ignored_in_training(cfg, default_env_config())
    if ignored:
        raise ValueError(f"{', '.join(ignored)} set, but training never reads env.task: the curriculum draws "
                         "every episode's terrain and command (curriculum.stages.<stage>.terrain_probs and "
                         "its command ranges); drop the override or set the curriculum's")
    seed = cfg["seed"]
    if not 0 <= seed < 2**31:
        raise ValueError(f"seed={seed!r} must be an integer in [0, 2^31)")
    if "obs_keys" not in cfg["policy"]:
        raise ValueError(f"policy={cfg['policy'].get('kind', cfg['policy'])!r} is an evaluation "
                         "policy; train one of conf/policy's networks: perceptual, blind")
    sensor_pipeline(cfg["transforms"])  # raises on bad clip/noise/ablation values
    algo = cfg["algo"]
    for key in ("gamma", "lmbda"):
        if not 0 < algo[key] <= 1:
            raise ValueError(f"algo.{key}={algo[key]} must lie in (0, 1]")
    for key in ("clip_epsilon", "lr", "max_grad_norm"):
        if not algo[key] > 0:
            raise ValueError(f"algo.{key}={algo[key]} must be > 0")
    for key in ("critic_coeff", "entropy_coeff"):
        if algo[key] < 0:
            raise ValueError(f"algo.{key}={algo[key]} must be >= 0")
    for key in ("epochs", "minibatches", "rollout_steps"):
        if algo[key] < 1:
            raise ValueError(f"algo.{key}={algo[key]!r} must be an integer >= 1")
    batch = cfg["env"]["num_envs"] * algo["rollout_steps"]
    if batch % algo["minibatches"]:
        raise ValueError(f"env.num_envs * algo.rollout_steps = {batch} is not divisible by "
                         f"algo.minibatches={algo['minibatches']}")
    workers = resolve_workers(cfg)
    if cfg["env"]["num_envs"] % workers:
        raise ValueError(f"env.num_envs={cfg['env']['num_envs']} must be divisible by "
                         f"collector.workers={workers}")
    if cfg["logger"]["backend"] not in ("csv", "tensorboard", "wandb"):
        raise ValueError(f"logger.backend={cfg['logger']['backend']!r}; allowed: csv, tensorboard, wandb")
    for key, low in (("checkpoint_every", 1), ("total_frames", 0), ("max_hours", 0)):
        value = cfg[key]
        if value is not None and value < low:
            raise ValueError(f"{key}={value!r} must be {'an integer' if key != 'max_hours' else 'a number'} >= {low}")
    threads = cfg["collector"]["threads_per_worker"]
    if threads < 1:
        raise ValueError(f"collector.threads_per_worker={threads!r} must be an integer >= 1")
    from sparsevis.distributed import validate_collector_backend

    validate_collector_backend(cfg["collector"])
    from sparsevis.envs.batched import N_ACTIONS

    build_actor_critic(cfg["policy"], env_observation_dims(cfg["env"]), N_ACTIONS)
    curriculum = curriculum_from_config(cfg["curriculum"])
    if cfg.get("stage") is not None:
        curriculum.start_at(cfg["stage"], alone=True)
    if cfg.get("init_from") is not None:
        try:  # a path or a shipped policy's name, resolved as make_learner will load it
            load_policy(cfg["init_from"])
        except FileNotFoundError as err:
            raise FileNotFoundError(f"init_from={cfg['init_from']!r}: {err}") from err
    if cfg.get("resume") is not None and not os.path.exists(cfg["resume"]):
        raise FileNotFoundError(f"resume={cfg['resume']!r} does not exist")
    return curriculum


def resolve_workers(cfg: Mapping) -> int:
    workers = cfg["collector"]["workers"]
    if workers == "auto":
        workers = max(1, min(usable_cores(), cfg["env"]["num_envs"]))
        while cfg["env"]["num_envs"] % workers:
            workers -= 1
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"collector.workers={workers!r} must be 'auto' or an integer >= 1")
    return workers


# --------------------------------------------------------------------------------------
# pieces
# --------------------------------------------------------------------------------------
def make_train_env(env_cfg: Mapping, transforms_cfg: Mapping, num_envs: int, seed: int,
                   sampler, threads: int = 1, initial_levels=None):
    """One collector worker's env: batched locomotion env -> sensor pipeline -> episode return
    and length (``episode_return``, ``step_count``); ``initial_levels``: its robots' terrain
    levels to start from (``[num_envs, len(TERRAIN_KINDS)]``)."""
    torch.set_num_threads(threads)
    env = make_env({**env_cfg, "num_envs": num_envs}, seed=seed, task_sampler=sampler,
                   initial_levels=initial_levels)
    episode_stats = Compose(RewardSum(in_keys=["reward"], out_keys=["episode_return"]), StepCounter())
    return TransformedEnv(env, sensor_pipeline(transforms_cfg)).append_transform(episode_stats)


def make_collector(cfg: Mapping, actor, sampler, seed: int, initial_levels=None):
    """torchrl collector over ``workers`` batched envs, each with num_envs / workers robots.
    ``initial_levels`` (``[num_envs, len(TERRAIN_KINDS)]``, or None): row i goes to robot i,
    the batch's row i (worker w holds rows w * num_envs / workers onwards)."""
    workers = resolve_workers(cfg)
    per_worker = cfg["env"]["num_envs"] // workers
    frames = cfg["env"]["num_envs"] * cfg["algo"]["rollout_steps"]
    threads = cfg["collector"]["threads_per_worker"]
    env_fns = [functools.partial(make_train_env, cfg["env"], cfg["transforms"], per_worker,
                                 worker_seed(seed, w), sampler, threads,
                                 levels_slice(initial_levels, w * per_worker, per_worker))
               for w in range(workers)]
    # Collection and the PPO update take turns (the workers wait while the learner updates),
    # so the update may use every core.  Left alone, MultiSyncCollector would give this
    # process cores - workers threads (1 on a 2-core machine: a 1.6 s instead of 1.0 s update).
    learner_threads = usable_cores()
    if cfg["collector"].get("backend", "local") == "ray":  # Ray actors (sparsevis/distributed.py)
        from sparsevis.distributed import ray_collector

        return ray_collector(cfg["collector"], env_fns, actor, frames)
    if workers == 1:
        # The MLP policy needs no extra env transforms (no recurrent state to track).
        collector = Collector(env_fns[0](), actor, frames_per_batch=frames, total_frames=-1,
                              auto_register_policy_transforms=False)
        torch.set_num_threads(learner_threads)  # make_train_env set the worker's count here
        return collector
    # Each worker process seeds its own torch/numpy/python RNGs (action sampling, noise) too.
    # SIGINT/SIGTERM are ignored there: the learner stops the run (sparsevis/interrupt.py).
    env_fns = [functools.partial(ignore_interrupts, seeded_call, worker_seed(seed, w), fn)
               for w, fn in enumerate(env_fns)]
    return MultiSyncCollector(env_fns, actor, frames_per_batch=frames, total_frames=-1,
                              cat_results=0, num_threads=learner_threads)


def usable_cores() -> int:
    """CPU cores this process may run on (the affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def make_learner(cfg: Mapping, init_from: str | None):
    from sparsevis.envs.batched import N_ACTIONS

    actor, critic, norm = build_actor_critic(cfg["policy"], env_observation_dims(cfg["env"]), N_ACTIONS)
    if init_from is not None:
        src = load_policy(init_from)
        if src.policy_cfg["obs_keys"] != cfg["policy"]["obs_keys"]:
            raise ValueError(f"init_from={init_from!r} reads {src.policy_cfg['obs_keys']}, this "
                             f"run's policy reads {cfg['policy']['obs_keys']}")
        actor.load_state_dict(src.actor.state_dict())
        critic.load_state_dict(src.critic.state_dict())
    algo = cfg["algo"]
    loss = ClipPPOLoss(actor, critic, clip_epsilon=algo["clip_epsilon"],
                       entropy_coeff=algo["entropy_coeff"], critic_coeff=algo["critic_coeff"],
                       loss_critic_type="l2", normalize_advantage=algo["normalize_advantage"])
    gae = GAE(gamma=algo["gamma"], lmbda=algo["lmbda"], value_network=critic, average_gae=False)
    optim = torch.optim.Adam(loss.parameters(), lr=algo["lr"])
    return actor, critic, norm, loss, gae, optim


def ppo_update(batch: TensorDict, loss, gae, optim, algo: Mapping, min_std: float, actor,
               times: dict | None = None) -> dict:
    """GAE on the whole batch, then ``epochs`` x ``minibatches`` clipped-PPO steps.

    With ``algo.advantage_every_epoch`` the advantages are recomputed with the current critic
    before every epoch (torchrl's PPO recipe); by default they are computed once, before the
    first epoch, as raisimGymTorch (the paper's stack) does, which also spares 3 of the 4
    critic passes over the batch. ``times``, if a dict, accumulates the seconds spent in
    ``gae``, ``loss_forward``, ``backward`` and ``optimizer`` (``sparsevis.bench``)."""
    clock = time.perf_counter
    spent = {"gae": 0.0, "loss_forward": 0.0, "backward": 0.0, "optimizer": 0.0}
    flat_size = batch.numel()
    mb_size = flat_size // algo["minibatches"]
    sums = {"loss_objective": 0.0, "loss_critic": 0.0, "loss_entropy": 0.0}
    log_std = action_std_parameter(actor)
    for epoch in range(algo["epochs"]):
        if epoch == 0 or algo["advantage_every_epoch"]:
            t = clock()
            with torch.no_grad():
                gae(batch)
            spent["gae"] += clock() - t
        flat = batch.reshape(-1)
        perm = torch.randperm(flat_size)
        for k in range(algo["minibatches"]):
            t0 = clock()
            mb = flat[perm[k * mb_size:(k + 1) * mb_size]]
            out = loss(mb)
            total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
            t1 = clock()
            optim.zero_grad()
            total.backward()
            t2 = clock()
            torch.nn.utils.clip_grad_norm_(loss.parameters(), algo["max_grad_norm"])
            optim.step()
            with torch.no_grad():  # raisimGymTorch's floor: the std never drops below min_std
                log_std.clamp_(min=math.log(min_std))
            for key in sums:
                sums[key] += float(out[key].detach())
            t3 = clock()
            spent["loss_forward"] += t1 - t0
            spent["backward"] += t2 - t1
            spent["optimizer"] += t3 - t2
    if times is not None:
        for key, value in spent.items():
            times[key] = times.get(key, 0.0) + value
    n = algo["epochs"] * algo["minibatches"]
    return {k: v / n for k, v in sums.items()}


def batch_statistics(batch: TensorDict, control_dt: float) -> dict:
    nxt = batch.get("next")
    done = nxt.get("done").squeeze(-1)
    terminated = nxt.get("terminated").squeeze(-1)
    ret = nxt.get("episode_return").squeeze(-1)[done]
    steps = batch.numel()
    stats = {
        "episode_return": float(ret.mean()) if ret.numel() else float("nan"),
        "episode_length": float(nxt.get("step_count").squeeze(-1)[done].float().mean()) if done.any() else float("nan"),
        "falls_per_1k_steps": 1000.0 * float(terminated.sum()) / steps,
        "success_rate": float(nxt.get("success").squeeze(-1)[done].float().mean()) if done.any() else float("nan"),
    }
    for key in REWARD_LOG_TERMS:
        stats[f"reward_{key}"] = float(nxt.get(("reward_terms", key)).mean())
    # Per terrain: falls per 1,000 control steps spent on it, and on an obstacle the mean
    # terrain level (env.terrain_levels) of those steps; NaN where there is nothing to count.
    kind = batch.get(("task", "terrain")).reshape(terminated.shape)
    level = batch.get(("task", "level")).reshape(terminated.shape)
    for name in TRAINING_TERRAINS:
        on = kind == TERRAIN_KINDS.index(name)
        n_on = int(on.sum())
        stats[f"falls_per_1k_steps_{name}"] = (1000.0 * float((terminated & on).sum()) / n_on
                                               if n_on else float("nan"))
        if name != "flat":
            leveled = on & (level >= 0)
            stats[f"terrain_level_{name}"] = (float(level[leveled].float().mean()) if leveled.any()
                                              else float("nan"))
    # Success of the episodes that ended, per obstacle and height band (on their last step).
    stats.update(success_by_band(nxt.get(("task", "terrain")).reshape(done.shape),
                                 nxt.get(("task", "obstacle_height")).reshape(done.shape),
                                 nxt.get("success").reshape(done.shape), done))
    return stats


# --------------------------------------------------------------------------------------
# run directory, checkpoints, logs
# --------------------------------------------------------------------------------------
class CSVLog:
    """Appends one row per iteration to ``train_log.csv`` (kept across resumes)."""

    def __init__(self, path: Path, extra=None):
        self.path, self.extra = path, extra
        new = not path.exists()
        if not new:
            _upgrade_log_header(path)
        self._file = open(path, "a", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=LOG_COLUMNS)
        if new:
            self._writer.writeheader()

    def write(self, row: Mapping) -> None:
        self._writer.writerow({k: row.get(k, "") for k in LOG_COLUMNS})
        self._file.flush()
        if self.extra is not None:
            for key, value in row.items():
                if isinstance(value, (int, float)) and key != "iteration":
                    self.extra.log_scalar(key, value, step=int(row["frames"]))

    def close(self) -> None:
        self._file.close()
        if self.extra is not None:  # flush and close the event file / finish the W&B run
            self.extra.close()


def resumed_config(run_dir: Path, cfg: Mapping, overrides: Sequence[str] | None = None) -> dict:
    """The config a resumed run continues with: its saved ``config.yaml`` (the task, the
    networks, PPO and the curriculum stay those it was trained with), with the budget and
    run-time settings of ``RESUME_SETTINGS`` from the new command line. Any other key the
    command line changes is refused, naming it (``run_config.resume_conflicts``)."""
    if not run_dir.exists():
        raise FileNotFoundError(f"resume={str(run_dir)!r} does not exist")
    path = run_dir / "config.yaml"
    if not path.exists():
        raise FileNotFoundError(f"resume={str(run_dir)!r} holds no config.yaml: not a training run "
                                "directory (a run writes config.yaml, then checkpoints/last.pt)")
    saved = to_container(OmegaConf.load(path))
    conflicts = resume_conflicts(saved, cfg, overrides)
    if conflicts:
        raise ResumeConflict(describe_conflicts(conflicts, saved, cfg, str(run_dir)))
    # Runs saved before algo.advantage_every_epoch existed recomputed GAE every epoch.
    saved.setdefault("algo", {}).setdefault("advantage_every_epoch", True)
    return {**saved, **{k: cfg[k] for k in RESUME_SETTINGS if k in cfg}}


def _rewrite_log(path: Path, rows) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=LOG_COLUMNS)
        writer.writeheader()
        writer.writerows({k: r.get(k, "") for k in LOG_COLUMNS} for r in rows)
    os.replace(tmp, path)


def _upgrade_log_header(path: Path) -> None:
    """Rewrite a log written before a column was added under today's header (its rows keep
    their values; the new columns stay empty), so that resumed rows line up with the header."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if tuple(reader.fieldnames or ()) == LOG_COLUMNS:
            return
        rows = list(reader)
    _rewrite_log(path, rows)


def truncate_log(path: Path, last_iteration: int) -> None:
    """Drop the rows logged after the checkpoint a run resumes from (atomically)."""
    if not path.exists():
        return
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    keep = [r for r in rows if int(r["iteration"]) <= last_iteration]
    if len(keep) == len(rows):
        return
    _rewrite_log(path, keep)


#: What a run writes into its directory; ``overwrite=true`` removes these (and only these).
RUN_FILES = ("train_log.csv", "checkpoints", "logs", "config.yaml", "config.resume-*.yaml")


def prepare_run_dir(run_dir: Path, cfg: Mapping, resuming: bool, overwrite: bool = False) -> None:
    """Refuse to start a new run where one exists (unless ``overwrite``: its files are
    removed); clean temporary files of killed writes; write the resolved config."""
    holds_run = (run_dir / "checkpoints").exists() or (run_dir / "train_log.csv").exists()
    if not resuming and holds_run and not overwrite:
        raise FileExistsError(f"run directory {str(run_dir)!r} already holds a run; continue it with "
                              f"resume={str(run_dir)}, replace it with overwrite=true, or choose another run_dir=")
    if overwrite and holds_run:
        import shutil

        for pattern in RUN_FILES:
            for path in run_dir.glob(pattern):
                shutil.rmtree(path) if path.is_dir() else path.unlink()
    run_dir.mkdir(parents=True, exist_ok=True)
    for folder in (run_dir, run_dir / "checkpoints"):
        remove_stale_temporaries(folder)
    name = "config.yaml" if not resuming else f"config.resume-{time.strftime('%Y%m%d-%H%M%S')}.yaml"
    (run_dir / name).write_text(OmegaConf.to_yaml(OmegaConf.create(dict(cfg))))


def prepare(cfg: Mapping, run_dir: str | os.PathLike, overrides: Sequence[str] | None = None):
    """Every check of a run, then its directory: ``(cfg, run_dir, curriculum, resuming)``.

    Raises (``ValueError``, ``FileNotFoundError``, ``FileExistsError``) before anything is
    written or simulated. ``overrides``: the command line, for the resume rules."""
    resuming = cfg.get("resume") is not None
    overwrite = cfg.get("overwrite", False)
    if not isinstance(overwrite, bool):
        raise ValueError(f"overwrite={overwrite!r} must be true or false")
    if resuming and overwrite:
        raise ValueError("overwrite=true replaces a run and resume= continues one; give one of them")
    run_dir = Path(cfg["resume"] if resuming else run_dir)  # a resumed run continues in its own directory
    if resuming:  # (the saved config's own overwrite= is history, never acted on again)
        cfg = {**resumed_config(run_dir, cfg, overrides), "overwrite": False}
    curriculum = check_config(cfg)
    prepare_run_dir(run_dir, cfg, resuming, overwrite)
    return cfg, run_dir, curriculum, resuming


# --------------------------------------------------------------------------------------
# the loop
# --------------------------------------------------------------------------------------
def train(cfg: Mapping, run_dir: str | os.PathLike, overrides: Sequence[str] | None = None) -> dict:
    """Train; returns the final counters. ``cfg`` is the composed config as plain dicts;
    ``overrides`` the command line it was composed with (for the resume rules).

    SIGINT / SIGTERM (``interrupt.StopRequest``) end the run after the current iteration
    with a checkpoint; the counters then hold ``"stopped_by"`` (the signal's name)."""
    cfg, run_dir, curriculum, resuming = prepare(cfg, run_dir, overrides)
    with StopRequest() as stop_request:
        counters = _train(cfg, run_dir, curriculum, resuming, stop_request)
    if stop_request.requested is not None:
        counters["stopped_by"] = stop_request.requested.name
    return counters


def _train(cfg: Mapping, run_dir: Path, curriculum: Curriculum, resuming: bool, stop_request: StopRequest) -> dict:
    seed_everything(cfg["seed"])
    actor, critic, norm, loss, gae, optim = make_learner(cfg, cfg.get("init_from"))
    counters = {"iteration": 0, "frames": 0, "wall_time_s": 0.0}
    # Every robot's terrain levels (env.terrain_levels), [num_envs, len(TERRAIN_KINDS)]: the
    # last batch's, saved in last.pt and the start of every rebuilt collector; None: the
    # config's start levels (a new run, or levels off).
    levels = None
    last = run_dir / "checkpoints" / "last.pt"
    if resuming and last.exists():
        ckpt = load_checked(last)
        actor.load_state_dict(ckpt["policy"]["actor"])
        critic.load_state_dict(ckpt["policy"]["critic"])
        optim.load_state_dict(ckpt["optimizer"])
        curriculum.load_state_dict(ckpt["curriculum"])
        counters = dict(ckpt["counters"])
        set_rng_state(ckpt["rng"])
        levels = levels_from_checkpoint(ckpt.get("terrain_levels"), cfg["env"]["num_envs"])
    if resuming:  # without last.pt (killed before its first checkpoint) the run starts over
        truncate_log(run_dir / "train_log.csv", counters["iteration"])

    extra_logger = None
    if cfg["logger"]["backend"] != "csv":
        from torchrl.record.loggers import get_logger  # late: pulls optional dependencies

        extra_logger = get_logger(cfg["logger"]["backend"], logger_name=str(run_dir / "logs"),
                                  experiment_name=run_dir.name,
                                  wandb_kwargs={"project": cfg["logger"]["project"],
                                                "offline": bool(cfg["logger"].get("offline", False))})
    log = CSVLog(run_dir / "train_log.csv", extra_logger)
    algo, env_cfg = cfg["algo"], cfg["env"]
    min_std = float(cfg["policy"]["min_std"])
    control_dt = float(env_cfg["control_dt"])
    start_wall = time.time() - counters["wall_time_s"]
    max_s = None if cfg.get("max_hours") is None else 3600.0 * float(cfg["max_hours"])

    commit = git_commit()  # the code this (part of the) run trains with

    def save(path: Path, stage: str) -> None:
        meta = {"stage": stage, "frames": counters["frames"], "iteration": counters["iteration"],
                "wall_time_s": counters["wall_time_s"], "seed": cfg["seed"], "commit": commit,
                "stage_history": [r._asdict() if hasattr(r, "_asdict") else vars(r) for r in curriculum.history]}
        payload = with_checksum(policy_payload(actor, critic, cfg["policy"], env_cfg, cfg["transforms"], meta))
        if path.name.startswith("stage_"):
            save_checked(payload, path)
            return
        save_checked({"policy": payload, "optimizer": optim.state_dict(), "curriculum": curriculum.state_dict(),
                      "counters": dict(counters), "rng": rng_state(), "config": dict(cfg),
                      "terrain_levels": levels_checkpoint(levels)}, path)

    progress = None
    if cfg.get("progress", True):
        from tqdm import tqdm

        progress = tqdm(total=cfg.get("total_frames"), initial=counters["frames"], unit="frames",
                        dynamic_ncols=True)
    def budget_spent() -> bool:
        return ((cfg.get("total_frames") is not None and counters["frames"] >= cfg["total_frames"])
                or (max_s is not None and counters["wall_time_s"] >= max_s))

    stop = budget_spent()
    try:
        while not curriculum.finished and not stop and stop_request.requested is None:
            stage = curriculum.current_stage.name
            collector = make_collector(cfg, actor, curriculum.current_sampler(), cfg["seed"] + counters["iteration"],
                                       initial_levels=levels)
            t_collect = time.perf_counter()
            try:
                for batch in collector:
                    collect_s = time.perf_counter() - t_collect
                    t_update = time.perf_counter()
                    losses = ppo_update(batch, loss, gae, optim, algo, min_std, actor)
                    if env_cfg.get("terrain_levels") is not None:  # row i is robot i (make_collector)
                        levels = batch.get(("next", "task", "levels"))[:, -1].numpy().copy()
                    # Statistics after the update: the batch's log-probs were taken under the old ones.
                    norm.update(torch.cat([batch.get(k) for k in cfg["policy"]["obs_keys"]], dim=-1))
                    update_s = time.perf_counter() - t_update
                    frames = batch.numel()
                    counters["iteration"] += 1
                    counters["frames"] += frames
                    counters["wall_time_s"] = time.time() - start_wall
                    noise = policy_noise(actor, min_std)
                    row = {"iteration": counters["iteration"], "frames": counters["frames"], "stage": stage,
                           "stage_frames": curriculum.frames_in_stage + frames,
                           "policy_loss": losses["loss_objective"] + losses["loss_entropy"],
                           "value_loss": losses["loss_critic"], "entropy_loss": losses["loss_entropy"],
                           "policy_noise": noise, "fps": frames / (collect_s + update_s),
                           "real_time_factor": frames * control_dt / (collect_s + update_s),
                           "collect_s": collect_s, "update_s": update_s,
                           "wall_time_s": counters["wall_time_s"], **batch_statistics(batch, control_dt)}
                    log.write(row)
                    if progress is not None:
                        progress.update(frames)
                        progress.set_postfix(stage=stage, ret=f"{row['episode_return']:.1f}", noise=f"{noise:.3f}",
                                             fps=f"{row['fps']:.0f}", rtf=f"{row['real_time_factor']:.0f}x")
                    ended = curriculum.observe(noise, frames)
                    if ended:
                        save(run_dir / "checkpoints" / f"stage_{stage}.pt", stage)
                        curriculum.advance()
                    out_of_budget = budget_spent()
                    interrupted = stop_request.requested is not None
                    if ended or out_of_budget or interrupted or counters["iteration"] % cfg["checkpoint_every"] == 0:
                        save(last, stage)
                    if out_of_budget:
                        stop = True
                    if ended or stop or stop_request.requested is not None:  # (a signal during the save too)
                        break
                    collector.update_policy_weights_()  # only for a next batch of this collector
                    t_collect = time.perf_counter()
            except Exception:
                if stop_request.requested is None:
                    raise
                # Stopping, and the collector failed (its workers got the signal too): the
                # iteration in flight is abandoned; the learner holds the last finished one.
            finally:
                collector.shutdown()
    finally:
        log.close()
        if progress is not None:
            progress.close()
    save(last, curriculum.current_stage.name if not curriculum.finished else "done")
    return counters


def main() -> None:
    import sys

    import hydra
    from hydra.core.hydra_config import HydraConfig

    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(USAGE)

    @hydra.main(config_path="pkg://sparsevis.conf", config_name="train", version_base="1.3")
    def _app(cfg: DictConfig) -> None:
        plain = to_container(cfg)
        hc = HydraConfig.get()
        out_dir = Path(hc.runtime.output_dir)
        try:
            prepared = prepare(plain, out_dir, list(hc.overrides.task))
        except (ValueError, FileNotFoundError, FileExistsError) as err:
            _remove_if_made_for_us(out_dir)
            print(f"sparsevis.train: error: {err}", file=sys.stderr)
            sys.exit(2)
        cfg_r, run_dir, curriculum, resuming = prepared
        with StopRequest() as stop_request:
            try:
                counters = _train(cfg_r, run_dir, curriculum, resuming, stop_request)
            except KeyboardInterrupt:  # a second signal: the iteration in flight is abandoned
                kept = run_dir / "checkpoints" / "last.pt"
                print(f"stopped, the iteration in flight abandoned; "
                      + (f"continue from the last checkpoint with: python -m sparsevis.train resume={run_dir}"
                         if kept.exists() else f"no checkpoint yet: python -m sparsevis.train resume={run_dir} "
                         "starts the run over"), file=sys.stderr)
                sys.exit(stop_request.exit_status or 130)
        if stop_request.requested is not None:
            print(f"stopped at {counters['frames']} frames; continue with: python -m sparsevis.train "
                  f"resume={run_dir}", file=sys.stderr)
            sys.exit(stop_request.exit_status)

    _app()


USAGE = """\
usage: python -m sparsevis.train [key=value ...]      (every key of conf/train.yaml; -m sweeps)

  run_dir=DIR         where the run is written (default runs/<date>); refused if it holds a run
  resume=DIR          continue the run in DIR (its own config; may change only the budget,
                      checkpointing, progress, collector and logger)
  overwrite=true      replace the run in run_dir (its log, checkpoints and configs)
  total_frames=N      stop after N frames in all (default: when the curriculum finishes)
  max_hours=H         stop after H hours of wall-clock time
  checkpoint_every=K  iterations between periodic checkpoints (checkpoints/last.pt)
  seed=S  stage=NAME  init_from=POLICY  policy=blind  env.num_envs=N  collector.workers=N|auto

Ctrl-C / SIGTERM: the current iteration finishes, checkpoints/last.pt is written, exit 130 / 143.
The full configuration follows.
"""


def _remove_if_made_for_us(folder: Path) -> None:
    """Hydra creates the run directory before the checks run: remove it again if it is empty
    and was made by this process (refused configs leave nothing behind)."""
    try:
        if folder.is_dir() and not any(folder.iterdir()) and folder.stat().st_mtime >= _STARTED:
            folder.rmdir()
    except OSError:
        pass


_STARTED = time.time() - 1.0  # st_mtime has coarse resolution on some file systems


if __name__ == "__main__":
    main()
