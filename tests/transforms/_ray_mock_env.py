"""A tiny deterministic TorchRL environment emitting 11 ray distances, for the transform tests.

It is importable by name (``import _ray_mock_env``) so that ``ParallelEnv`` workers,
started with ``spawn``, can unpickle ``functools.partial(RayMockEnv, ...)``.

Clean ray values at step ``t`` (1-based ray numbers as in the paper):

* ray 1: 0.05 m (below the 0.1 m sensor minimum),
* rays 2-9: 0.5, 1.0, ..., 4.0 m, plus ``0.01 * t``,
* ray 10: 9.0 m (beyond the 8 m maximum),
* ray 11: ``+inf`` (no hit); with ``nan=True`` ray 9 reports ``NaN`` (no hit) as well.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

NUM_RAYS = 11


def clean_rays(step: torch.Tensor, nan: bool = False) -> torch.Tensor:
    """The rays the env emits for the given step counts (any shape) -> shape ``step.shape + (11,)``."""
    base = torch.tensor([0.05] + [0.5 * i for i in range(1, 9)] + [9.0, float("inf")])
    ramp = torch.zeros(NUM_RAYS)
    ramp[1:9] = 0.01
    rays = base + step.unsqueeze(-1).to(base.dtype) * ramp
    if nan:
        rays[..., 8] = float("nan")
    return rays


class RayMockEnv(EnvBase):
    """Deterministic env: ``rays`` (11 distances) observation, 1-D action, episodes of ``max_steps``."""

    def __init__(self, batch_size=(), max_steps: int = 4, nan: bool = False) -> None:
        super().__init__(device="cpu", batch_size=torch.Size(batch_size))
        self.max_steps = max_steps
        self.nan = nan
        bs = self.batch_size
        self.observation_spec = Composite(rays=Unbounded(shape=(*bs, NUM_RAYS)), shape=bs)
        self.action_spec = Bounded(low=-1.0, high=1.0, shape=(*bs, 1))
        self.reward_spec = Unbounded(shape=(*bs, 1))
        self.full_done_spec = Composite(
            done=Categorical(2, shape=(*bs, 1), dtype=torch.bool),
            terminated=Categorical(2, shape=(*bs, 1), dtype=torch.bool),
            shape=bs,
        )
        self.register_buffer("_count", torch.zeros(bs, dtype=torch.long))
        self.seed = None

    def _set_seed(self, seed: int | None) -> None:
        self.seed = seed  # the env itself is deterministic

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        reset = None if tensordict is None else tensordict.get("_reset", None)
        if reset is None:
            self._count.zero_()
        else:
            self._count[reset.reshape(self.batch_size)] = 0
        done = torch.zeros((*self.batch_size, 1), dtype=torch.bool)
        return TensorDict(
            rays=clean_rays(self._count, self.nan), done=done, terminated=done.clone(), batch_size=self.batch_size
        )

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        self._count += 1
        terminated = (self._count >= self.max_steps).unsqueeze(-1)
        return TensorDict(
            rays=clean_rays(self._count, self.nan),
            reward=tensordict["action"].clone(),
            done=terminated.clone(),
            terminated=terminated,
            batch_size=self.batch_size,
        )


# -- factories used by the batched-env fixtures (module-level: picklable for spawn) ----
NOISE_STD = 0.05
ABLATED_RAY = 8  # 1-based
RANDOM_P = 0.2


def all_three():
    """RayClip -> RayNoise(0.05 m, re-clipped) -> RayAblation(ray 8 fixed, p=0.2 per episode)."""
    from torchrl.envs import Compose

    from sparsevis.transforms import RayAblation, RayClip, RayNoise

    return Compose(
        RayClip(low=0.1, high=8.0),
        RayNoise(NOISE_STD, clip=(0.1, 8.0)),
        RayAblation(rays=[ABLATED_RAY], p=RANDOM_P, resample="episode"),
    )


def make_transformed_env(batch_size=(), max_steps: int = 4):
    from torchrl.envs import TransformedEnv

    return TransformedEnv(RayMockEnv(batch_size=batch_size, max_steps=max_steps), all_three())
