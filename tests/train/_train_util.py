"""Helpers of the training tests (imported by conftest.py and the test modules).

Every run here is tiny (2 robots, 8 control steps per iteration, 5-step episodes so that
episodes end inside a batch, one in-process collector) and lives in a temporary directory:
one ``train()`` call costs about a second of CPU.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import torch

from sparsevis.config import compose, to_container, typed_config

# 2 envs x 8 steps = 16 frames per iteration; 5-step episodes (0.05 s at 100 Hz).
TINY = (
    "env.num_envs=2",
    "algo.rollout_steps=8",
    "algo.minibatches=2",
    "collector.workers=1",
    "progress=false",
    "env.episode_length_s=0.05",
)
FRAMES_PER_ITER = 16
EPISODE_STEPS = 5
# min_policy_noise above init_std (1.0): every stage ends after its first update.
STAGE_SWITCH = ("curriculum.min_policy_noise=1.5", "curriculum.order=[warmup,alpha]")


def tiny_cfg(*overrides: str) -> dict:
    """The composed ``train`` config (plain dicts) with the tiny overrides, then ``overrides``."""
    return to_container(compose("train", [*TINY, *overrides]))


def tiny_settings(*overrides: str):
    """:func:`tiny_cfg` as the run's settings (``TrainConfig``): what the training components take."""
    return typed_config("train", tiny_cfg(*overrides))


def logged(value: float):
    """``value`` as ``train_log.csv`` holds it: to ``LOG_DIGITS`` (6) significant digits."""
    import pytest

    from sparsevis.training.train_log import LOG_DIGITS

    return pytest.approx(value, rel=0.5 * 10 ** (1 - LOG_DIGITS), abs=1e-12)


def read_log(run_dir) -> tuple[list[str], list[dict]]:
    """(header, rows) of ``train_log.csv``; values as strings."""
    with open(Path(run_dir) / "train_log.csv", newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        return list(reader.fieldnames or []), rows


def log_lines(run_dir) -> list[str]:
    return (Path(run_dir) / "train_log.csv").read_text().splitlines()


def finite(value: str) -> bool:
    return value != "" and math.isfinite(float(value))


def load_ckpt(path) -> dict:
    from sparsevis.checkpoint import load_checked

    return load_checked(path)


def state_equal(a, b) -> bool:
    """Two (nested) state dicts hold the same keys and equal tensors/values."""
    if isinstance(a, torch.Tensor) or isinstance(b, torch.Tensor):
        return isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor) and a.shape == b.shape and torch.equal(a, b)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(state_equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(state_equal(x, y) for x, y in zip(a, b))
    return a == b


def obs_keys(actor) -> list[str]:
    """The observation keys an actor reads."""
    return [k for k in actor.in_keys if k not in ("loc", "scale")]


def env_for(policy, num_envs: int = 2, seed: int = 0):
    """The env a loaded policy was trained in (its own env and sensor configs)."""
    from torchrl.envs import TransformedEnv

    from sparsevis.envs import make_env
    from sparsevis.transforms import sensor_pipeline

    env = make_env(policy.env_cfg, seed=seed, num_envs=num_envs)
    return TransformedEnv(env, sensor_pipeline(policy.transforms_cfg))


# A network policy config and observation widths for tests that build networks without an env.
PLAIN_POLICY = {
    "name": "perceptual",
    "obs_keys": ["proprio", "rays"],
    "hidden": [128, 256, 128],
    "init_std": 1.0,
    "min_std": 0.2,
}


def obs_dims() -> dict[str, int]:
    """The env's observation widths, the privileged features included."""
    from sparsevis.envs.privileged import PRIVILEGED_DIM

    return {"proprio": 37, "rays": 11, "privileged": PRIVILEGED_DIM}


def random_obs(n: int, seed: int = 0):
    """``n`` rows of standard-normal observations of every key of :func:`obs_dims`."""
    from tensordict import TensorDict

    g = torch.Generator().manual_seed(seed)
    return TensorDict({k: torch.randn(n, d, generator=g) for k, d in obs_dims().items()}, batch_size=[n])


@torch.no_grad()
def randomise_weights(network, std: float = 1.0) -> None:
    """Normal weights of std ``std`` in every linear layer (the output layers start tiny)."""
    for layer in network.modules():
        if isinstance(layer, torch.nn.Linear):
            layer.weight.normal_(std=std)
