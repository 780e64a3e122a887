"""Teacher-student distillation (DAgger): the student collects with its own actions, a frozen
teacher labels every visited observation with its mean action, and the student's mean action
is regressed onto it (Lee et al. 2020; Miki et al. 2022; rsl_rl's ``Distillation``, whose
defaults ``conf/student/distill.yaml`` takes: MSE, learning rate 1e-3). The teacher reads the
env's privileged terrain features (``+teacher=privileged``); the student only its sensors."""

from __future__ import annotations

import math
from typing import Mapping

import torch
from tensordict import TensorDict

from sparsevis.policy import LoadedPolicy, action_std_parameter
from sparsevis.schema import PPOConfig


def mean_action(actor, td: TensorDict) -> torch.Tensor:
    """The mean of ``actor``'s action distribution on the observations of ``td`` (a shallow
    copy: ``td`` keeps its own ``loc`` and ``scale``)."""
    return actor.get_dist(td.clone(False)).base_dist.loc


def check_teacher(teacher: LoadedPolicy, observations: Mapping[str, int], where: str) -> None:
    """``ValueError`` naming what the teacher reads that the env does not emit."""
    missing = [k for k in teacher.obs_keys if k not in observations]
    if missing:
        hint = " (env.privileged_obs=true: +student=distill sets it)" if "privileged" in missing else ""
        raise ValueError(
            f"{where}: the teacher reads {missing}, not among the env's observations {sorted(observations)}{hint}"
        )


def distill_update(batch: TensorDict, actor, teacher: LoadedPolicy, optim, algo: PPOConfig, min_std: float) -> dict:
    """``epochs`` x ``minibatches`` steps of the mean squared error between the student's mean
    action and the teacher's on the batch's observations; the same keys as ``ppo_update``
    (the distillation loss as ``loss_objective``)."""
    flat, size = batch.reshape(-1), batch.numel()
    with torch.no_grad():
        target = mean_action(teacher.actor, flat)
    mb_size = size // algo.minibatches
    log_std, total = action_std_parameter(actor), 0.0
    for _ in range(algo.epochs):
        perm = torch.randperm(size, device=batch.device)
        for k in range(algo.minibatches):
            idx = perm[k * mb_size : (k + 1) * mb_size]
            loss = (mean_action(actor, flat[idx]) - target[idx]).pow(2).sum(-1).mean()
            optim.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(actor.parameters(), algo.max_grad_norm)
            optim.step()
            with torch.no_grad():
                log_std.clamp_(min=math.log(min_std))
            total += float(loss.detach())
    n = algo.epochs * algo.minibatches
    return {"loss_objective": total / n, "loss_critic": 0.0, "loss_entropy": 0.0, "loss_symmetry": 0.0, "kl": None}
