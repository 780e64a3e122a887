"""The training loop: ``train`` (checks and run directory, then the loop under a
``StopRequest``) and ``_Run`` (learner, resume from ``last.pt``, collection, update, log,
stage switching, checkpoints), split along its steps as rsl_rl's runner is."""

from __future__ import annotations

import os
import time
from dataclasses import asdict
from pathlib import Path
from typing import Mapping, Sequence

import torch

from sparsevis.checkpoint import fork_checkpoint, last_checkpoint, load_checked, save_checked, with_checksum
from sparsevis.curriculum import Curriculum
from sparsevis.envs.terrain_levels import levels_checkpoint, levels_from_checkpoint
from sparsevis.interrupt import StopRequest
from sparsevis.policy import (
    actor_obs_keys,
    critic_extra_norm,
    critic_obs_keys,
    load_policy,
    load_widened,
    network_config,
    policy_noise,
    policy_payload,
)
from sparsevis.provenance import git_commit
from sparsevis.schema import LoggerConfig, TrainConfig
from sparsevis.seeding import rng_state, seed_everything, set_rng_state
from sparsevis.training.checks import observation_dims
from sparsevis.training.distill import check_teacher, distill_update
from sparsevis.training.factories import make_collector, make_learner
from sparsevis.training.run_dir import prepare
from sparsevis.training.statistics import batch_statistics
from sparsevis.training.symmetry import make_symmetry
from sparsevis.training.train_log import CSVLog, truncate_log
from sparsevis.training.update import ppo_update
from sparsevis.training.widen import widened_optimizer_state


def train(cfg: Mapping, run_dir: str | os.PathLike, overrides: Sequence[str] | None = None) -> dict:
    """Train; returns the final counters. ``cfg`` is the composed config as plain dicts, checked
    once here (``run_dir.prepare``) into the settings the components take; ``overrides`` the
    command line it was composed with (for the resume rules).

    SIGINT / SIGTERM (``interrupt.StopRequest``) end the run after the current iteration
    with a checkpoint; the counters then hold ``"stopped_by"`` (the signal's name)."""
    settings, run_dir, curriculum, resuming, lock = prepare(cfg, run_dir, overrides)
    with lock, StopRequest() as stop_request:
        counters = _train(settings, run_dir, curriculum, resuming, stop_request)
    if stop_request.requested is not None:
        counters["stopped_by"] = stop_request.requested.name
    return counters


def on_cpu(obj):
    """``obj`` (nested dicts, lists, tensors) with every tensor on the CPU (the same tensor
    where it already is)."""
    if isinstance(obj, torch.Tensor):
        return obj.cpu()
    if isinstance(obj, dict):
        return {k: on_cpu(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(on_cpu(v) for v in obj)
    return obj


def _train(
    settings: TrainConfig, run_dir: Path, curriculum: Curriculum, resuming: bool, stop_request: StopRequest
) -> dict:
    """Run the loop of ``train`` in ``run_dir`` (prepared); returns the final counters."""
    return _Run(settings, run_dir, curriculum, resuming, stop_request).run()


def _teacher(settings: TrainConfig):
    """The frozen teacher of ``distill_from`` (checked against the env's observations), or None."""
    if not settings.distill_from:
        return None
    teacher = load_policy(settings.distill_from)
    check_teacher(teacher, observation_dims(settings), f"distill_from={settings.distill_from!r}")
    for p in teacher.actor.parameters():
        p.requires_grad_(False)
    return teacher


class _Run:
    """One training run: the learner (restored from ``last.pt`` or a fork's where there is
    one), its log and its checkpoints; ``run`` iterates the curriculum's stages, one collector
    each, until the curriculum ends, the budget is spent or a stop is requested.

    Args:
        settings: the run's settings (``run_dir.prepare``).
        run_dir: the run directory (``run_dir.prepare``).
        curriculum: the run's curriculum, at its start (a checkpoint moves it on).
        resuming: the run continues its own ``last.pt``.
        stop_request: the signals that end the run after the current iteration.
    """

    def __init__(
        self, settings: TrainConfig, run_dir: Path, curriculum: Curriculum, resuming: bool, stop_request: StopRequest
    ):
        seed_everything(settings.seed)
        self.settings, self.run_dir, self.curriculum, self.stop_request = settings, run_dir, curriculum, stop_request
        self.last = last_checkpoint(run_dir)
        # A resumed run's weights are last.pt's: its init_from is not read again (it may be gone,
        # or recorded as a path on another machine).
        # A fork (fork_from=) starts from another run's last.pt as a resume does, in its own directory.
        state = self.last if resuming and self.last.exists() else fork_checkpoint(settings.fork_from)
        init_from = None if state is not None else settings.init_from
        self.actor, self.critic, self.norm, self.loss, self.gae, self.optim = make_learner(settings, init_from)
        policy = settings.policy  # the networks' NetworkPolicyConfig
        obs_keys = critic_obs_keys(policy)
        self.extra_norm, self.extra_keys = critic_extra_norm(self.critic), obs_keys[len(policy.obs_keys) :]
        self.symmetry = make_symmetry(settings.algo, obs_keys, settings.env.sensor.n_rays)
        self.teacher = _teacher(settings)
        self.record = asdict(settings)  # the plain config checkpoints and policy files hold
        self.counters = {"iteration": 0, "frames": 0, "wall_time_s": 0.0}
        # Every robot's terrain levels (env.terrain_levels), [num_envs, len(TERRAIN_KINDS)]: the
        # last batch's, saved in last.pt and the start of every rebuilt collector; None: the
        # config's start levels (a new run, or levels off).
        self.levels = None
        if state is not None:
            self._restore(state)
        if resuming:  # without last.pt (killed before its first checkpoint) the run starts over
            truncate_log(run_dir / "train_log.csv", self.counters["iteration"])
        self.log = CSVLog(run_dir / "train_log.csv", _extra_logger(settings.logger, run_dir))
        self.min_std = float(policy.min_std)
        self.control_dt = float(settings.env.control_dt)
        self.start_wall = time.time() - self.counters["wall_time_s"]
        self.max_s = None if settings.max_hours is None else 3600.0 * settings.max_hours
        self.commit = git_commit()  # the code this (part of the) run trains with
        self.progress = None
        if settings.progress:
            from tqdm import tqdm

            total = settings.total_frames
            self.progress = tqdm(total=total, initial=self.counters["frames"], unit="frames", dynamic_ncols=True)

    def _restore(self, state: Path) -> None:
        ckpt = load_checked(state)
        widened = self._load_networks(ckpt["policy"])
        optim = widened_optimizer_state(ckpt["optimizer"], self.optim) if widened else ckpt["optimizer"]
        if optim is not None:
            self.optim.load_state_dict(optim)
        else:  # moments that do not fit: Adam starts afresh, the rate carries over (desired_kl adapts it)
            for group in self.optim.param_groups:
                group["lr"] = ckpt["optimizer"]["param_groups"][0]["lr"]
        self.curriculum.load_state_dict(ckpt["curriculum"])
        self.counters = dict(ckpt["counters"])
        set_rng_state(ckpt["rng"])
        self.levels = levels_from_checkpoint(ckpt.get("terrain_levels"), self.settings.env.num_envs)

    def _load_networks(self, policy: Mapping) -> bool:
        """The actor's and the critic's weights from a checkpoint's policy; a network that reads
        inputs the checkpoint's did not (a teacher forked from a plain run: ``+teacher=privileged
        fork_from=...``) is widened with zero weights on them. Returns whether one was."""
        source, ours = network_config(policy["policy_cfg"]), self.settings.policy
        widened = [
            load_widened(net, state, keys(source), keys(ours))
            for net, state, keys in (
                (self.actor, policy["actor"], actor_obs_keys),
                (self.critic, policy["critic"], critic_obs_keys),
            )
        ]
        return any(widened)

    def save(self, path: Path, stage: str) -> None:
        """A checkpoint at ``path``: the whole training state for ``last.pt``, the policy file
        alone for a stage's end or a snapshot."""
        counters, settings = self.counters, self.settings
        meta = {
            "stage": stage,
            "frames": counters["frames"],
            "iteration": counters["iteration"],
            "wall_time_s": counters["wall_time_s"],
            "seed": settings.seed,
            "commit": self.commit,
            "stage_history": [r._asdict() if hasattr(r, "_asdict") else vars(r) for r in self.curriculum.history],
        }
        # Files hold CPU tensors whatever the run's device (a GPU run's policy loads anywhere).
        record = self.record
        policy = policy_payload(self.actor, self.critic, record["policy"], record["env"], record["transforms"], meta)
        payload = with_checksum(on_cpu(policy))
        if path.name != self.last.name:
            save_checked(payload, path)
            return
        save_checked(
            {
                "policy": payload,
                "optimizer": on_cpu(self.optim.state_dict()),
                "curriculum": self.curriculum.state_dict(),
                "counters": dict(counters),
                "rng": rng_state(),
                "config": record,
                "terrain_levels": levels_checkpoint(self.levels),
            },
            path,
        )

    def budget_spent(self) -> bool:
        total, counters = self.settings.total_frames, self.counters
        return (total is not None and counters["frames"] >= total) or (
            self.max_s is not None and counters["wall_time_s"] >= self.max_s
        )

    def run(self) -> dict:
        curriculum, stop = self.curriculum, self.budget_spent()
        try:
            while not curriculum.finished and not stop and self.stop_request.requested is None:
                collector = make_collector(
                    self.settings,
                    self.actor,
                    curriculum.current_sampler(),
                    self.settings.seed + self.counters["iteration"],
                    initial_levels=self.levels,
                )
                try:
                    stop = self._run_stage(collector, curriculum.current_stage.name)
                except Exception:
                    if self.stop_request.requested is None:
                        raise
                    # Stopping, and the collector failed (its workers got the signal too): the
                    # iteration in flight is abandoned; the learner holds the last finished one.
                finally:
                    collector.shutdown()
        finally:
            self.log.close()
            if self.progress is not None:
                self.progress.close()
        self.save(self.last, curriculum.current_stage.name if not curriculum.finished else "done")
        return self.counters

    def _run_stage(self, collector, stage: str) -> bool:
        """Iterate ``collector`` until ``stage`` ends, the budget is spent or a stop is
        requested; returns whether the budget is spent."""
        t_collect = time.perf_counter()
        for batch in collector:
            collect_s = time.perf_counter() - t_collect
            noise, frames = self._iteration(batch, stage, collect_s)
            ended = self.curriculum.observe(noise, frames)
            if ended:
                self.save(self.run_dir / "checkpoints" / f"stage_{stage}.pt", stage)
                self.curriculum.advance()
            out_of_budget = self.budget_spent()
            self._checkpoint(stage, force=ended or out_of_budget or self.stop_request.requested is not None)
            if ended or out_of_budget or self.stop_request.requested is not None:  # (a signal during the save too)
                return out_of_budget
            collector.update_policy_weights_()  # only for a next batch of this collector
            t_collect = time.perf_counter()
        return False

    def _iteration(self, batch, stage: str, collect_s: float) -> tuple[float, int]:
        """The PPO update on one collected batch, the statistics and the log row; returns the
        policy noise after the update and the batch's frames."""
        settings, counters = self.settings, self.counters
        t_update = time.perf_counter()
        if self.teacher is not None:
            losses = distill_update(batch, self.actor, self.teacher, self.optim, settings.algo, self.min_std)
        else:
            losses = ppo_update(
                batch, self.loss, self.gae, self.optim, settings.algo, self.min_std, self.actor, symmetry=self.symmetry
            )
        if settings.env.terrain_levels is not None:  # row i is robot i (make_collector)
            self.levels = batch.get(("next", "task", "levels"))[:, -1].cpu().numpy().copy()
        # Statistics after the update: the batch's log-probs were taken under the old ones.
        self.norm.update(torch.cat([batch.get(k) for k in settings.policy.obs_keys], dim=-1))
        if self.extra_norm is not None:  # the asymmetric critic's own inputs
            self.extra_norm.update(torch.cat([batch.get(k) for k in self.extra_keys], dim=-1))
        update_s = time.perf_counter() - t_update
        frames = batch.numel()
        counters["iteration"] += 1
        counters["frames"] += frames
        counters["wall_time_s"] = time.time() - self.start_wall
        noise = policy_noise(self.actor, self.min_std)
        row = {
            "iteration": counters["iteration"],
            "frames": counters["frames"],
            "stage": stage,
            "stage_frames": self.curriculum.frames_in_stage + frames,
            "policy_loss": losses["loss_objective"] + losses["loss_entropy"],
            "value_loss": losses["loss_critic"],
            "entropy_loss": losses["loss_entropy"],
            "policy_noise": noise,
            "fps": frames / (collect_s + update_s),
            "real_time_factor": frames * self.control_dt / (collect_s + update_s),
            "collect_s": collect_s,
            "update_s": update_s,
            "wall_time_s": counters["wall_time_s"],
            "learning_rate": self.optim.param_groups[0]["lr"],
            "approx_kl": losses["kl"],
            "symmetry_loss": losses["loss_symmetry"] if self.symmetry is not None else None,
            **batch_statistics(batch, self.control_dt),
        }
        self.log.write(row)
        if self.progress is not None:
            self.progress.update(frames)
            self.progress.set_postfix(
                stage=stage,
                ret=f"{row['episode_return']:.1f}",
                noise=f"{noise:.3f}",
                fps=f"{row['fps']:.0f}",
                rtf=f"{row['real_time_factor']:.0f}x",
            )
        return noise, frames

    def _checkpoint(self, stage: str, force: bool) -> None:
        """``last.pt`` every ``checkpoint_every`` iterations (or now, where ``force``), and a
        snapshot every ``snapshot_every``."""
        iteration = self.counters["iteration"]
        if force or iteration % self.settings.checkpoint_every == 0:
            self.save(self.last, stage)
        every = self.settings.snapshot_every
        if every and iteration % every == 0:
            # Kept for evaluating a run along its way: one checkpoint is one noisy point of a
            # policy that changes every update.  A resume after a crash re-writes the ones past
            # last.pt, as it truncates the log there.
            self.save(self.run_dir / "checkpoints" / f"frames_{self.counters['frames']:010d}.pt", stage)


def _extra_logger(logger: LoggerConfig, run_dir: Path):
    """The logger beside the CSV log (``logger.backend``: tensorboard, wandb, ...); None for csv."""
    if logger.backend == "csv":
        return None
    from torchrl.record.loggers import get_logger  # late: pulls optional dependencies

    return get_logger(
        logger.backend,
        logger_name=str(run_dir / "logs"),
        experiment_name=run_dir.name,
        wandb_kwargs={"project": logger.project, "offline": bool(logger.offline)},
    )
