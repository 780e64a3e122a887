"""The keys of the batched envs (both backends): their TorchRL specs and one step's TensorDict.

``LocomotionEnv`` (``batched.py``, numpy buffers on the host) and ``WarpLocomotionEnv``
(``warp/env.py``, torch tensors on the device) serve the same keys (``batched.py``'s module
docstring lists them): ``make_specs`` is the spec of both, ``output_tensordict`` the
TensorDict both assemble from their buffers, each copied by the backend's own ``take``.
"""

from __future__ import annotations

from typing import Callable, Mapping

import torch
from tensordict import TensorDict
from torchrl.data import Categorical, Composite, Unbounded

from sparsevis.envs.privileged import PRIVILEGED_DIM
from sparsevis.envs.task import PROPRIO_DIM, REWARD_TERM_NAMES
from sparsevis.envs.terrain import TERRAIN_KINDS

N_ACTIONS = 12
#: The ``task`` sub-TensorDict's keys, in order.
TASK_KEYS = ("terrain", "command", "goal_x", "level", "levels", "obstacle_height")


def make_specs(env, n: int) -> None:
    """Set ``env``'s observation, action, reward and done specs for ``n`` robots (batch
    ``[n]``), with ``env.n_rays`` rays and, when ``env.privileged``, the critic's features."""
    b = (n,)
    terms = Composite({k: Unbounded((*b, 1)) for k in REWARD_TERM_NAMES}, shape=b)
    env.observation_spec = Composite(
        proprio=Unbounded((*b, PROPRIO_DIM)),
        rays=Unbounded((*b, env.n_rays)),
        base_pos=Unbounded((*b, 3)),
        success=Categorical(2, (*b, 1), dtype=torch.bool),
        diverged=Categorical(2, (*b, 1), dtype=torch.bool),
        task=Composite(
            terrain=Categorical(len(TERRAIN_KINDS), (*b, 1), dtype=torch.int64),
            command=Unbounded((*b, 3)),
            goal_x=Unbounded((*b, 1)),
            # the episode's terrain level (env.terrain_levels); -1: none
            level=Unbounded((*b, 1), dtype=torch.int64),
            levels=Unbounded((*b, len(TERRAIN_KINDS)), dtype=torch.int64),  # per kind; -1: none
            obstacle_height=Unbounded((*b, 1)),  # m, riser or step height; NaN: none
            shape=b,
        ),
        reward_terms=terms,
        shape=b,
    )
    if env.privileged:  # the asymmetric critic's terrain features (envs/privileged.py)
        env.observation_spec["privileged"] = Unbounded((*b, PRIVILEGED_DIM))
    env.action_spec = Unbounded((*b, N_ACTIONS))
    env.reward_spec = Unbounded((*b, 1))
    env.done_spec = Composite(
        {k: Categorical(2, (*b, 1), dtype=torch.bool) for k in ("done", "terminated", "truncated")},
        shape=b,
    )


def output_tensordict(buf: Mapping, take: Callable, batch_size, device, privileged: bool = False) -> TensorDict:
    """One step's TensorDict of the observation keys: each of ``buf`` (``proprio``, ``rays``,
    ``base_pos``, ``success``, ``diverged``, ``TASK_KEYS``, ``terms`` with a column per reward
    term and, with ``privileged``, ``privileged``) as ``take`` copies it to a tensor."""
    td = TensorDict(
        {
            "proprio": take(buf["proprio"]),
            "rays": take(buf["rays"]),
            "base_pos": take(buf["base_pos"]),
            "success": take(buf["success"]),
            "diverged": take(buf["diverged"]),
            "task": TensorDict({k: take(buf[k]) for k in TASK_KEYS}, batch_size=batch_size),
            "reward_terms": TensorDict(
                {k: take(buf["terms"][:, j : j + 1]) for j, k in enumerate(REWARD_TERM_NAMES)}, batch_size=batch_size
            ),
        },
        batch_size=batch_size,
        device=device,
    )
    if privileged:
        td.set("privileged", take(buf["privileged"]))
    return td
