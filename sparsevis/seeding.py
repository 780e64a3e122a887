"""Seeds and RNG states of a training run, as plain values (checkpoints load weights-only).

Every generator a run draws from is seeded from the run's ``seed``:

* the learner process: torch, numpy and python's ``random`` (minibatch order), seeded with
  ``seed`` and saved in ``last.pt`` (``rng_state``), restored on resume;
* collector worker ``w`` of the collector started at iteration ``i``: its env (sub-env ``k``
  seeded ``worker_seed + k``, terrains, commands, initial states) and its global torch /
  numpy / python RNGs (action sampling, sensor noise) from
  ``worker_seed(seed + i, w)``. A resumed run starts a new collector, so its workers are
  seeded from the iteration it resumes at: a function of what ``last.pt`` holds.
"""

from __future__ import annotations

import random
from typing import Callable, Mapping

import numpy as np
import torch

__all__ = ["rng_state", "seed_everything", "seeded_call", "set_rng_state", "worker_seed"]

_WORKER_STRIDE = 1000  # sub-envs of one worker use worker_seed + k, k < num_envs / workers


def worker_seed(collector_seed: int, worker: int) -> int:
    """Seed of collector worker ``worker`` (its sub-env ``k`` gets this + ``k``)."""
    return int(collector_seed) + _WORKER_STRIDE * int(worker)


def seed_everything(seed: int) -> None:
    """Seed this process's torch, numpy and python generators."""
    torch.manual_seed(seed)
    np.random.seed(seed % 2**32)
    random.seed(seed)


def seeded_call(seed: int, fn: Callable, *args, **kwargs):
    """``seed_everything(seed)`` then ``fn(*args, **kwargs)``: a worker's env factory that
    seeds the worker process it runs in (picklable with ``functools.partial``)."""
    seed_everything(seed)
    return fn(*args, **kwargs)


def rng_state() -> dict:
    """This process's generator states as tensors and plain containers."""
    kind, keys, pos, has_gauss, gauss = np.random.get_state()
    state = {
        "torch": torch.get_rng_state(),
        "numpy": {
            "kind": kind,
            "keys": torch.from_numpy(keys.astype(np.int64)),
            "pos": int(pos),
            "has_gauss": int(has_gauss),
            "cached_gaussian": float(gauss),
        },
        "python": random.getstate(),
    }
    if torch.cuda.is_available() and torch.cuda.is_initialized():  # a run on the GPU samples there
        state["torch_cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: Mapping) -> None:
    """Restore what :func:`rng_state` returned (also the numpy tuple older checkpoints hold)."""
    torch.set_rng_state(state["torch"])
    if "torch_cuda" in state and torch.cuda.is_available():  # (a run resumed on fewer GPUs: those there are)
        for index, cuda_state in enumerate(state["torch_cuda"][: torch.cuda.device_count()]):
            torch.cuda.set_rng_state(cuda_state, index)
    npy = state["numpy"]
    if isinstance(npy, Mapping):
        npy = (npy["kind"], npy["keys"].numpy().astype(np.uint32), npy["pos"], npy["has_gauss"], npy["cached_gaussian"])
    np.random.set_state(npy)
    py = state["python"]
    random.setstate((py[0], tuple(py[1]), py[2]))
