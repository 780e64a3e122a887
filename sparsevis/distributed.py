"""``collector.backend=ray``: training's collection on Ray workers, through torchrl's
``Collector(backend="ray")`` (its ``RayCollector``), one Ray actor per collector worker.

    python -m sparsevis.train collector.backend=ray collector.workers=2                 # a local Ray instance
    python -m sparsevis.train collector.backend=ray collector.workers=16 collector.ray.address=auto   # a cluster

The batches are those of the local collector: keys, shapes ``[num_envs, rollout_steps]``
(torchrl stacks one batch per worker, ``[workers, envs per worker, steps]``; the worker dim
is folded into the env dim, in worker order as ``MultiSyncCollector(cat_results=0)`` does),
and the workers get the learner's weights after every update. On a multi-node cluster
(``ray start --head`` on one node, ``ray start --address=<head>:6379`` on the others) every
node needs this package installed as on the driver; ``collector.ray.address=auto`` (or
``ray://<head>:10001``) joins it.
"""

from __future__ import annotations

import sys
from typing import Callable, Iterator, Sequence

from tensordict import TensorDictBase

from sparsevis.schema.train import COLLECTOR_BACKENDS, CollectorConfig, RayCollectorConfig

#: ``collector.backend`` (and ``collector.ray``'s ranges): the rules of their schema fields,
#: ``sparsevis.schema.CollectorConfig``.
BACKENDS = COLLECTOR_BACKENDS
#: How long the learner waits for the workers to join the weight sync (torchrl's default: 60 s).
WEIGHT_SYNC_TIMEOUT_S = 600.0


def ray_init_config(ray: RayCollectorConfig, workers: int) -> dict:
    """``ray.init`` keywords: join ``address``, or start a local instance sized for the workers."""
    config = {"address": ray.address, "include_dashboard": False, "log_to_driver": False}
    if config["address"] is None:
        config["num_cpus"] = max(workers * ray.num_cpus_per_worker, 1)
        mb = ray.object_store_memory_mb
        if mb:
            config["object_store_memory"] = int(mb) * 1024**2
    return config


class RayCollection:
    """torchrl's Ray collector with the batch layout of the local collector."""

    def __init__(self, collector, policy):
        self.collector, self.policy = collector, policy
        self.update_policy_weights_()  # the workers start from the learner's weights

    def __iter__(self) -> Iterator[TensorDictBase]:
        for batch in self.collector:
            yield batch.flatten(0, 1)  # [workers, envs per worker, steps] -> [envs, steps]

    def update_policy_weights_(self) -> None:
        self.collector.update_policy_weights_(self.policy)

    def shutdown(self) -> None:
        self.collector.shutdown()


def ray_collector(
    collector: CollectorConfig, env_fns: Sequence[Callable], policy, frames_per_batch: int
) -> RayCollection:
    """One Ray actor per env constructor, synchronous: each batch holds every worker's share."""
    from torchrl.collectors import Collector

    from sparsevis.torchrl_compat import set_ray_weight_sync_timeout

    set_ray_weight_sync_timeout(WEIGHT_SYNC_TIMEOUT_S)

    ray = collector.ray
    ray_collection = Collector(
        list(env_fns),
        policy,
        backend="ray",
        sync=True,
        frames_per_batch=frames_per_batch,
        # torchrl 0.14.1's RayCollector yields nothing for total_frames=-1 ("endless" elsewhere)
        total_frames=sys.maxsize,
        backend_options={
            "ray_init_config": ray_init_config(ray, len(env_fns)),
            # torchrl's default asks each actor for 0.2 GPU where CUDA is visible and 2 GB
            "remote_configs": {"num_cpus": ray.num_cpus_per_worker, "num_gpus": 0},
            "collector_kwargs": {"auto_register_policy_transforms": False},
        },
    )
    return RayCollection(ray_collection, policy)
