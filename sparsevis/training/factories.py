"""The pieces a run is built from: one collector worker's env, the collector over the
workers, the learner (actor-critic, ``ClipPPOLoss``, GAE, optimiser), on the run's ``device``
(``checks.resolve_device``; with ``env.backend=warp`` the env's worlds live there too)."""

from __future__ import annotations

import dataclasses
import functools

import torch  # before dm_control (see the notes on an EGL import-order crash)
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs import Compose, RewardSum, StepCounter, TransformedEnv
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from sparsevis.envs.factory import make_env
from sparsevis.envs.terrain_levels import levels_slice
from sparsevis.interrupt import ignore_interrupts
from sparsevis.policy import actor_obs_keys, build_actor_critic, critic_obs_keys, load_policy, load_widened
from sparsevis.schema import EnvConfig, TrainConfig, TransformsConfig
from sparsevis.seeding import seeded_call, worker_seed
from sparsevis.training.checks import observation_dims, resolve_device, resolve_workers, usable_cores
from sparsevis.transforms import sensor_pipeline


def make_train_env(
    env: EnvConfig,
    transforms: TransformsConfig,
    num_envs: int,
    seed: int,
    sampler,
    threads: int = 1,
    initial_levels=None,
    device="cpu",
):
    """One collector worker's env: batched locomotion env -> sensor pipeline -> episode return
    and length (``episode_return``, ``step_count``); ``initial_levels``: its robots' terrain
    levels to start from (``[num_envs, len(TERRAIN_KINDS)]``); ``device``: where its tensors
    live (and, with ``env.backend=warp``, where its worlds are stepped)."""
    torch.set_num_threads(threads)
    share = dataclasses.replace(env, num_envs=num_envs)
    batched = make_env(share, seed=seed, task_sampler=sampler, initial_levels=initial_levels, device=device)
    episode_stats = Compose(RewardSum(in_keys=["reward"], out_keys=["episode_return"]), StepCounter())
    pipeline = sensor_pipeline(transforms)
    return TransformedEnv(batched, pipeline).append_transform(episode_stats)


def make_collector(settings: TrainConfig, actor, sampler, seed: int, initial_levels=None):
    """torchrl collector over ``workers`` batched envs, each with num_envs / workers robots.
    ``initial_levels`` (``[num_envs, len(TERRAIN_KINDS)]``, or None): row i goes to robot i,
    the batch's row i (worker w holds rows w * num_envs / workers onwards)."""
    workers = resolve_workers(settings)
    per_worker = settings.env.num_envs // workers
    frames = settings.env.num_envs * settings.algo.rollout_steps
    threads = settings.collector.threads_per_worker
    device = resolve_device(settings)  # cpu unless env.backend=warp (checks.resolve_device)
    env_fns = [
        functools.partial(
            make_train_env,
            settings.env,
            settings.transforms,
            per_worker,
            worker_seed(seed, w),
            sampler,
            threads,
            levels_slice(initial_levels, w * per_worker, per_worker),
            device,
        )
        for w in range(workers)
    ]
    # Collection and the PPO update take turns (the workers wait while the learner updates),
    # so the update may use every core.  Left alone, MultiSyncCollector would give this
    # process cores - workers threads (1 on a 2-core machine: a 1.6 s instead of 1.0 s update).
    learner_threads = usable_cores()
    if settings.collector.backend == "ray":  # Ray actors (sparsevis/distributed.py)
        from sparsevis.distributed import ray_collector

        return ray_collector(settings.collector, env_fns, actor, frames)
    if workers == 1:
        # The Warp env, the policy and the batch share the run's device: nothing crosses it.
        placement = {"device": device} if settings.env.backend == "warp" else {}
        # The MLP policy needs no extra env transforms (no recurrent state to track).
        collector = Collector(
            env_fns[0](),
            actor,
            frames_per_batch=frames,
            total_frames=-1,
            auto_register_policy_transforms=False,
            **placement,
        )
        torch.set_num_threads(learner_threads)  # make_train_env set the worker's count here
        return collector
    # Each worker process seeds its own torch/numpy/python RNGs (action sampling, noise) too.
    # SIGINT/SIGTERM are ignored there: the learner stops the run (sparsevis/interrupt.py).
    env_fns = [
        functools.partial(ignore_interrupts, seeded_call, worker_seed(seed, w), fn) for w, fn in enumerate(env_fns)
    ]
    return MultiSyncCollector(
        env_fns, actor, frames_per_batch=frames, total_frames=-1, cat_results=0, num_threads=learner_threads
    )


def make_learner(settings: TrainConfig, init_from: str | None):
    """The run's actor, critic, observation normaliser, ``ClipPPOLoss``, GAE and Adam, on its
    device; ``init_from``: a policy (a path or a shipped name) whose weights it starts from."""
    from sparsevis.envs.batched import N_ACTIONS

    policy = settings.policy  # the networks' NetworkPolicyConfig
    actor, critic, norm = build_actor_critic(policy, observation_dims(settings), N_ACTIONS)
    device = resolve_device(settings)
    # Before the loss is built: ClipPPOLoss keeps its own references to the parameters.
    actor.to(device), critic.to(device)  # (norm is a module of both)
    if init_from is not None:
        src = load_policy(init_from)
        if src.config.obs_keys != policy.obs_keys:
            raise ValueError(
                f"init_from={init_from!r} reads {src.config.obs_keys}, this run's policy reads {policy.obs_keys}"
            )
        # a teacher's actor or an asymmetric critic from a plain policy: widened
        for name, net, state, keys in (
            ("actor", actor, src.actor.state_dict(), actor_obs_keys),
            ("critic", critic, src.critic.state_dict(), critic_obs_keys),
        ):
            try:
                load_widened(net, state, keys(src.config), keys(policy))
            except ValueError as err:
                raise ValueError(f"init_from={init_from!r}'s {name} {err}") from None
    algo = settings.algo
    loss = ClipPPOLoss(
        actor,
        critic,
        clip_epsilon=algo.clip_epsilon,
        entropy_coeff=algo.entropy_coeff,
        critic_coeff=algo.critic_coeff,
        loss_critic_type="l2",
        normalize_advantage=algo.normalize_advantage,
    )
    gae = GAE(gamma=algo.gamma, lmbda=algo.lmbda, value_network=critic, average_gae=False)
    optim = torch.optim.Adam(loss.parameters(), lr=algo.lr)
    return actor, critic, norm, loss, gae, optim
