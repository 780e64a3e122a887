"""Fixtures for the ray-transform tests.

``ParallelEnv`` workers are slow to spawn, so the whole suite uses two of them, shared
by every test class (session scope), both carrying ``_ray_mock_env.all_three()``
(RayClip -> RayNoise(0.05 m, re-clipped) -> RayAblation(ray 8, p=0.2 per episode)):

* ``penv_inside``: ``ParallelEnv(2, TransformedEnv(RayMockEnv(), all_three()))``,
* ``penv_outside``: ``TransformedEnv(ParallelEnv(2, RayMockEnv), all_three())``.

Each test class checks its own transform's effect on them.
"""

from __future__ import annotations

import functools

import pytest
import torch
from torchrl.envs import ParallelEnv, TransformedEnv

from _ray_mock_env import RayMockEnv, all_three, make_transformed_env


@pytest.fixture(scope="session")
def penv_inside():
    env = ParallelEnv(2, functools.partial(make_transformed_env, max_steps=50), mp_start_method="spawn")
    env.set_seed(0)
    yield env
    env.close()


@pytest.fixture(scope="session")
def penv_outside():
    base = ParallelEnv(2, functools.partial(RayMockEnv, max_steps=50), mp_start_method="spawn")
    env = TransformedEnv(base, all_three())
    torch.manual_seed(0)
    env.set_seed(0)
    yield env
    env.close()


@pytest.fixture
def seeded():
    """Resets torch's global RNG so that every test is reproducible on its own."""
    torch.manual_seed(0)
    yield
