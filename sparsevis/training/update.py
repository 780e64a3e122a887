"""The PPO update of one batch (GAE, then clipped-PPO minibatch steps with the std floor)."""

from __future__ import annotations

import math
import time
from typing import Mapping

import torch
from tensordict import TensorDict

from sparsevis.policy import action_std_parameter


def ppo_update(
    batch: TensorDict, loss, gae, optim, algo: Mapping, min_std: float, actor, times: dict | None = None
) -> dict:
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
        perm = torch.randperm(flat_size, device=batch.device)  # the CPU generator on the CPU, as before
        for k in range(algo["minibatches"]):
            t0 = clock()
            mb = flat[perm[k * mb_size : (k + 1) * mb_size]]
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
