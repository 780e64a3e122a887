"""The optimiser's state for networks widened to new inputs (``policy.widened_state``)."""

from __future__ import annotations

import copy
from typing import Mapping

import torch

from sparsevis.policy import zero_padded_columns

__all__ = ["widened_optimizer_state"]


def widened_optimizer_state(saved: Mapping, optim: torch.optim.Optimizer) -> dict | None:
    """``saved`` (an Adam ``state_dict`` of the same networks before they were widened) made to
    fit ``optim``'s parameters: each moment of a widened first layer gets zero columns for the
    new inputs, so the old weights keep their step sizes and the new ones start from rest, as a
    first step from zero weights would. ``None`` where the two do not have the same parameters
    in the same order, or a parameter changed otherwise than by gaining input columns."""
    params = [p for group in optim.param_groups for p in group["params"]]
    saved_ids = [i for group in saved["param_groups"] for i in group["params"]]
    if len(saved_ids) != len(params):
        return None
    state = copy.deepcopy(dict(saved))
    for index, param in zip(saved_ids, params):
        moments = state["state"].get(index, {})
        for key, value in list(moments.items()):
            if not isinstance(value, torch.Tensor) or value.shape == param.shape or value.ndim == 0:
                continue
            if value.ndim != 2 or value.shape[0] != param.shape[0] or value.shape[1] > param.shape[1]:
                return None
            moments[key] = zero_padded_columns(value, param.shape)
    return state
