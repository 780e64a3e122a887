"""A network widened for new inputs: the weights of one that read only the first of them, with
zero weights on the new ones, so that it computes exactly what the source did (a teacher's
actor or an asymmetric critic started from a plain policy, a fork that adds the ray history)."""

from __future__ import annotations

from typing import Mapping, Sequence

import torch
from torch import nn


def zero_padded_columns(value: torch.Tensor, shape: torch.Size) -> torch.Tensor:
    """``value`` in the leading columns of zeros of ``shape``: a first layer's weights (or
    their optimiser moments) with columns for new inputs."""
    out = torch.zeros(shape, dtype=value.dtype, device=value.device)
    out[:, : value.shape[1]] = value
    return out


def widened_state(source: Mapping[str, torch.Tensor], network: nn.Module) -> dict:
    """``network``'s state dict built from a ``source`` network that read only the first of its
    inputs (a critic from a policy without ``critic_obs_keys``, a teacher's actor from one
    without ``actor_extra_keys``): the source's weights, with zero weights on the new inputs, so
    the network computes exactly what the source did; the new inputs' normaliser starts fresh."""
    state = network.state_dict()
    first = next(k for k in state if k.endswith("net.0.weight"))
    for key, value in source.items():
        if key == first:
            state[key] = zero_padded_columns(value, state[key].shape)
        elif key in state:
            state[key] = value.clone()
    return state


#: The name the asymmetric critic's callers use.
widened_critic_state = widened_state


def load_widened(network: nn.Module, state: Mapping, source_keys: Sequence[str], keys: Sequence[str]) -> bool:
    """Load ``state``, of a network that read ``source_keys``, into ``network``, which reads
    ``keys``: as it is where they agree, widened (``widened_state``) where ``keys`` are
    ``source_keys`` followed by new inputs; ``ValueError`` naming both otherwise. Returns
    whether it widened."""
    source_keys, keys = list(source_keys), list(keys)
    if keys == source_keys:
        network.load_state_dict(state)
        return False
    if keys[: len(source_keys)] != source_keys:
        raise ValueError(f"reads {source_keys}, this run's reads {keys}")
    network.load_state_dict(widened_state(state, network))
    return True
