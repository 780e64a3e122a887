"""The PPO update of one batch (GAE, then clipped-PPO minibatch steps with the std floor), with
the learning rate fixed (the paper's) or following the policy's KL (rsl_rl's adaptive rate)."""

from __future__ import annotations

import math
import time


import torch
from tensordict import TensorDict

from sparsevis.policy import action_std_parameter
from sparsevis.schema import PPOConfig
from sparsevis.training.symmetry import Symmetry

#: rsl_rl's adaptive schedule (legged_gym's PPO): the rate is divided by 1.5 when a minibatch's
#: KL exceeds twice ``algo.desired_kl`` and multiplied by 1.5 below half of it, within these bounds.
LR_FACTOR, LR_MIN, LR_MAX = 1.5, 1e-5, 1e-2


def adapted_lr(lr: float, kl: float, desired_kl: float) -> float:
    """The next learning rate after a minibatch whose KL(old policy || current) was ``kl``."""
    if kl > 2.0 * desired_kl:
        return max(LR_MIN, lr / LR_FACTOR)
    if 0.0 < kl < desired_kl / 2.0:
        return min(LR_MAX, lr * LR_FACTOR)
    return lr


def policy_kl(mb: TensorDict, actor) -> float:
    """Mean KL(old || current) of the minibatch's actions: the Gaussians the batch was collected
    with (its ``loc``, ``scale``) against the current actor's on the same observations."""
    with torch.no_grad():
        current = actor.get_dist(mb.clone(False))  # a shallow copy: the batch keeps its old loc/scale
        old = torch.distributions.Normal(mb["loc"], mb["scale"])
        kl = torch.distributions.kl_divergence(old, current.base_dist).sum(-1)
    return float(kl.mean())


def ppo_update(
    batch: TensorDict,
    loss,
    gae,
    optim,
    algo: PPOConfig,
    min_std: float,
    actor,
    times: dict | None = None,
    symmetry: Symmetry | None = None,
) -> dict:
    """GAE on the whole batch, then ``epochs`` x ``minibatches`` clipped-PPO steps.

    With ``algo.advantage_every_epoch`` the advantages are recomputed with the current critic
    before every epoch (torchrl's PPO recipe); by default they are computed once, before the
    first epoch, as raisimGymTorch (the paper's stack) does, which also spares 3 of the 4
    critic passes over the batch. With ``algo.desired_kl`` set, each minibatch's KL before its
    step adapts ``optim``'s learning rate (:func:`adapted_lr`; the rate lives in the optimizer's
    state, so it carries over updates and resumes); the mean KL is returned as ``kl``.
    With ``symmetry`` (``algo.symmetry``, ``training/symmetry.py``) each minibatch's step
    is taken on it and its mirror, plus the mirror loss where configured (returned as
    ``loss_symmetry``); the KL is the original minibatch's. ``times``, if a dict, accumulates the seconds spent in ``gae``, ``loss_forward``,
    ``backward`` and ``optimizer`` (``sparsevis.bench``)."""
    clock = time.perf_counter
    spent = {"gae": 0.0, "loss_forward": 0.0, "backward": 0.0, "optimizer": 0.0}
    flat_size = batch.numel()
    mb_size = flat_size // algo.minibatches
    sums = {"loss_objective": 0.0, "loss_critic": 0.0, "loss_entropy": 0.0, "loss_symmetry": 0.0}
    log_std = action_std_parameter(actor)
    desired_kl, kls = algo.desired_kl, []
    for epoch in range(algo.epochs):
        if epoch == 0 or algo.advantage_every_epoch:
            t = clock()
            with torch.no_grad():
                gae(batch)
            spent["gae"] += clock() - t
        flat = batch.reshape(-1)
        perm = torch.randperm(flat_size, device=batch.device)  # the CPU generator on the CPU, as before
        for k in range(algo.minibatches):
            t0 = clock()
            mb = flat[perm[k * mb_size : (k + 1) * mb_size]]
            if desired_kl is not None:  # rsl_rl: the rate set from this minibatch's KL, then its step
                kls.append(policy_kl(mb, actor))
                for group in optim.param_groups:
                    group["lr"] = adapted_lr(group["lr"], kls[-1], desired_kl)
            if symmetry is not None:
                mb = symmetry.augmented(mb)
            out = loss(mb)
            out["loss_symmetry"] = symmetry.loss(actor, mb) if symmetry is not None else torch.zeros(())
            total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"] + out["loss_symmetry"]
            t1 = clock()
            optim.zero_grad()
            total.backward()
            t2 = clock()
            torch.nn.utils.clip_grad_norm_(loss.parameters(), algo.max_grad_norm)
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
    n = algo.epochs * algo.minibatches
    return {**{k: v / n for k, v in sums.items()}, "kl": sum(kls) / len(kls) if kls else None}
