"""The training loop: ``train`` (checks and run directory, then the loop under a
``StopRequest``) and ``_train`` (learner, resume from ``last.pt``, collection, update,
log, stage switching, checkpoints)."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Mapping, Sequence

import torch

from sparsevis.checkpoint import fork_checkpoint, last_checkpoint, load_checked, save_checked, with_checksum
from sparsevis.curriculum import Curriculum
from sparsevis.envs.terrain_levels import levels_checkpoint, levels_from_checkpoint
from sparsevis.interrupt import StopRequest
from sparsevis.policy import critic_extra_norm, critic_obs_keys, policy_noise, policy_payload
from sparsevis.provenance import git_commit
from sparsevis.seeding import rng_state, seed_everything, set_rng_state
from sparsevis.training.factories import make_collector, make_learner
from sparsevis.training.run_dir import prepare
from sparsevis.training.statistics import batch_statistics
from sparsevis.training.symmetry import make_symmetry
from sparsevis.training.train_log import CSVLog, truncate_log
from sparsevis.training.update import ppo_update


def train(cfg: Mapping, run_dir: str | os.PathLike, overrides: Sequence[str] | None = None) -> dict:
    """Train; returns the final counters. ``cfg`` is the composed config as plain dicts;
    ``overrides`` the command line it was composed with (for the resume rules).

    SIGINT / SIGTERM (``interrupt.StopRequest``) end the run after the current iteration
    with a checkpoint; the counters then hold ``"stopped_by"`` (the signal's name)."""
    cfg, run_dir, curriculum, resuming, lock = prepare(cfg, run_dir, overrides)
    with lock, StopRequest() as stop_request:
        counters = _train(cfg, run_dir, curriculum, resuming, stop_request)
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


def _train(cfg: Mapping, run_dir: Path, curriculum: Curriculum, resuming: bool, stop_request: StopRequest) -> dict:
    seed_everything(cfg["seed"])
    last = last_checkpoint(run_dir)
    # A resumed run's weights are last.pt's: its init_from is not read again (it may be gone,
    # or recorded as a path on another machine).
    # A fork (fork_from=) starts from another run's last.pt as a resume does, in its own directory.
    state = last if resuming and last.exists() else fork_checkpoint(cfg.get("fork_from"))
    init_from = None if state is not None else cfg.get("init_from")
    actor, critic, norm, loss, gae, optim = make_learner(cfg, init_from)
    extra_norm, extra_keys = critic_extra_norm(critic), critic_obs_keys(cfg["policy"])[len(cfg["policy"]["obs_keys"]) :]
    symmetry = make_symmetry(cfg["algo"], critic_obs_keys(cfg["policy"]), cfg["env"]["sensor"]["n_rays"])
    counters = {"iteration": 0, "frames": 0, "wall_time_s": 0.0}
    # Every robot's terrain levels (env.terrain_levels), [num_envs, len(TERRAIN_KINDS)]: the
    # last batch's, saved in last.pt and the start of every rebuilt collector; None: the
    # config's start levels (a new run, or levels off).
    levels = None
    if state is not None:
        ckpt = load_checked(state)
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

        extra_logger = get_logger(
            cfg["logger"]["backend"],
            logger_name=str(run_dir / "logs"),
            experiment_name=run_dir.name,
            wandb_kwargs={"project": cfg["logger"]["project"], "offline": bool(cfg["logger"].get("offline", False))},
        )
    log = CSVLog(run_dir / "train_log.csv", extra_logger)
    algo, env_cfg = cfg["algo"], cfg["env"]
    min_std = float(cfg["policy"]["min_std"])
    control_dt = float(env_cfg["control_dt"])
    start_wall = time.time() - counters["wall_time_s"]
    max_s = None if cfg.get("max_hours") is None else 3600.0 * float(cfg["max_hours"])

    commit = git_commit()  # the code this (part of the) run trains with

    def save(path: Path, stage: str) -> None:
        meta = {
            "stage": stage,
            "frames": counters["frames"],
            "iteration": counters["iteration"],
            "wall_time_s": counters["wall_time_s"],
            "seed": cfg["seed"],
            "commit": commit,
            "stage_history": [r._asdict() if hasattr(r, "_asdict") else vars(r) for r in curriculum.history],
        }
        # Files hold CPU tensors whatever the run's device (a GPU run's policy loads anywhere).
        payload = with_checksum(on_cpu(policy_payload(actor, critic, cfg["policy"], env_cfg, cfg["transforms"], meta)))
        if path.name != last.name:  # a stage's end or a snapshot: the policy file alone
            save_checked(payload, path)
            return
        save_checked(
            {
                "policy": payload,
                "optimizer": on_cpu(optim.state_dict()),
                "curriculum": curriculum.state_dict(),
                "counters": dict(counters),
                "rng": rng_state(),
                "config": dict(cfg),
                "terrain_levels": levels_checkpoint(levels),
            },
            path,
        )

    progress = None
    if cfg.get("progress", True):
        from tqdm import tqdm

        progress = tqdm(total=cfg.get("total_frames"), initial=counters["frames"], unit="frames", dynamic_ncols=True)

    def budget_spent() -> bool:
        return (cfg.get("total_frames") is not None and counters["frames"] >= cfg["total_frames"]) or (
            max_s is not None and counters["wall_time_s"] >= max_s
        )

    stop = budget_spent()
    try:
        while not curriculum.finished and not stop and stop_request.requested is None:
            stage = curriculum.current_stage.name
            collector = make_collector(
                cfg, actor, curriculum.current_sampler(), cfg["seed"] + counters["iteration"], initial_levels=levels
            )
            t_collect = time.perf_counter()
            try:
                for batch in collector:
                    collect_s = time.perf_counter() - t_collect
                    t_update = time.perf_counter()
                    losses = ppo_update(batch, loss, gae, optim, algo, min_std, actor, symmetry=symmetry)
                    if env_cfg.get("terrain_levels") is not None:  # row i is robot i (make_collector)
                        levels = batch.get(("next", "task", "levels"))[:, -1].cpu().numpy().copy()
                    # Statistics after the update: the batch's log-probs were taken under the old ones.
                    norm.update(torch.cat([batch.get(k) for k in cfg["policy"]["obs_keys"]], dim=-1))
                    if extra_norm is not None:  # the asymmetric critic's own inputs
                        extra_norm.update(torch.cat([batch.get(k) for k in extra_keys], dim=-1))
                    update_s = time.perf_counter() - t_update
                    frames = batch.numel()
                    counters["iteration"] += 1
                    counters["frames"] += frames
                    counters["wall_time_s"] = time.time() - start_wall
                    noise = policy_noise(actor, min_std)
                    row = {
                        "iteration": counters["iteration"],
                        "frames": counters["frames"],
                        "stage": stage,
                        "stage_frames": curriculum.frames_in_stage + frames,
                        "policy_loss": losses["loss_objective"] + losses["loss_entropy"],
                        "value_loss": losses["loss_critic"],
                        "entropy_loss": losses["loss_entropy"],
                        "policy_noise": noise,
                        "fps": frames / (collect_s + update_s),
                        "real_time_factor": frames * control_dt / (collect_s + update_s),
                        "collect_s": collect_s,
                        "update_s": update_s,
                        "wall_time_s": counters["wall_time_s"],
                        "learning_rate": optim.param_groups[0]["lr"],
                        "approx_kl": losses["kl"],
                        "symmetry_loss": losses["loss_symmetry"] if symmetry is not None else None,
                        **batch_statistics(batch, control_dt),
                    }
                    log.write(row)
                    if progress is not None:
                        progress.update(frames)
                        progress.set_postfix(
                            stage=stage,
                            ret=f"{row['episode_return']:.1f}",
                            noise=f"{noise:.3f}",
                            fps=f"{row['fps']:.0f}",
                            rtf=f"{row['real_time_factor']:.0f}x",
                        )
                    ended = curriculum.observe(noise, frames)
                    if ended:
                        save(run_dir / "checkpoints" / f"stage_{stage}.pt", stage)
                        curriculum.advance()
                    out_of_budget = budget_spent()
                    interrupted = stop_request.requested is not None
                    if ended or out_of_budget or interrupted or counters["iteration"] % cfg["checkpoint_every"] == 0:
                        save(last, stage)
                    if cfg.get("snapshot_every") and counters["iteration"] % cfg["snapshot_every"] == 0:
                        # Kept for evaluating a run along its way: one checkpoint is one noisy
                        # point of a policy that changes every update.  A resume after a crash
                        # re-writes the ones past last.pt, as it truncates the log there.
                        save(run_dir / "checkpoints" / f"frames_{counters['frames']:010d}.pt", stage)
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
