"""Hydra sweeps on launchers: the callback that pins each local job to a core of its own.

``conf/hydra/launcher/``: ``cores`` (hydra-joblib-launcher: as many jobs at once as usable
cores, each pinned to one), ``slurm`` (hydra-submitit-launcher on a SLURM cluster) and
``slurm_local`` (the same launcher with submitit's local executor, which runs the jobs as
processes of this machine: how ``slurm`` is tested here)::

    python -m sparsevis.evaluate -m hydra/launcher=cores checkpoint=anymal_b_delta scenario=stairs_v06 \\
        transforms.noise.std=0.01,0.03,0.07
    python -m sparsevis.evaluation.gather results/eval/multirun/<date>
    python -m sparsevis.train -m hydra/launcher=slurm hydra.launcher.partition=cpu seed=0,1,2

A pinned job sees one core (``os.sched_getaffinity``), so training's ``collector.workers=auto``
and its learner threads follow (one process, one thread) and jobs do not compete for cores.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig


class PinCores(Callback):
    """On job start, pin the job's process to a free core of the machine; free it on job end.

    A core is claimed with an exclusive ``flock`` on ``<lock_dir>/core<k>.lock`` (released by
    the kernel if the job dies), so jobs of unequal length never share a core. Where every
    core is taken (more jobs than cores), the job runs unpinned. Only in multirun jobs.
    """

    def __init__(self, lock_dir: str):
        self.lock_dir = lock_dir
        self._lock: Any = None
        self._affinity: set[int] | None = None

    def on_job_start(self, config: DictConfig, **kwargs: Any) -> None:
        if not hasattr(os, "sched_setaffinity"):
            return
        self._affinity = os.sched_getaffinity(0)
        Path(self.lock_dir).mkdir(parents=True, exist_ok=True)
        for core in sorted(self._affinity):
            handle = open(Path(self.lock_dir) / f"core{core}.lock", "w")
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                continue
            self._lock = handle
            os.sched_setaffinity(0, {core})
            _limit_threads(1)
            return

    def on_job_end(self, config: DictConfig, job_return: Any = None, **kwargs: Any) -> None:
        if self._lock is not None:  # a reused worker process gets every core back, then re-pins
            os.sched_setaffinity(0, self._affinity)
            self._lock.close()
            self._lock = None


def _limit_threads(n: int) -> None:
    import torch

    torch.set_num_threads(n)
