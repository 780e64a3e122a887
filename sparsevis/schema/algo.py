"""Schema of the ``algo`` group (``conf/algo/ppo.yaml``): PPO, Table II."""

from __future__ import annotations

from dataclasses import dataclass

from omegaconf import MISSING


@dataclass
class PPOConfig:
    gamma: float = MISSING
    lmbda: float = MISSING
    clip_epsilon: float = MISSING
    critic_coeff: float = MISSING
    entropy_coeff: float = MISSING
    lr: float = MISSING
    epochs: int = MISSING
    minibatches: int = MISSING
    max_grad_norm: float = MISSING
    rollout_steps: int = MISSING
    normalize_advantage: bool = MISSING
    advantage_every_epoch: bool = MISSING
