"""Schema of the ``algo`` group (``conf/algo/ppo.yaml``): PPO, Table II."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from omegaconf import MISSING

from .rules import ruled

#: ``algo.symmetry``: the paper's PPO, or rsl_rl's mirror augmentation with or without its loss.
SYMMETRY_MODES = ("none", "augment", "augment_and_loss")


@dataclass
class PPOConfig:
    gamma: float = ruled(gt=0, le=1)
    lmbda: float = ruled(gt=0, le=1)
    clip_epsilon: float = ruled(gt=0)
    critic_coeff: float = ruled(ge=0)
    entropy_coeff: float = ruled(ge=0)
    lr: float = ruled(gt=0)
    epochs: int = ruled(ge=1, integer=True)
    minibatches: int = ruled(ge=1, integer=True)
    max_grad_norm: float = ruled(gt=0)
    rollout_steps: int = ruled(ge=1, integer=True)
    normalize_advantage: bool = MISSING
    advantage_every_epoch: bool = MISSING
    # null: lr fixed (the paper's); a number: the rate follows the policy's KL (rsl_rl's schedule)
    desired_kl: Optional[float] = ruled(None, gt=0)
    # none: the paper's; augment / augment_and_loss: mirrored minibatches (training/symmetry.py)
    symmetry: str = ruled("none", choices=SYMMETRY_MODES)
    symmetry_coeff: float = ruled(1.0, ge=0)
