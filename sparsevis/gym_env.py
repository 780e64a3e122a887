"""Gymnasium API of the locomotion env: one robot (``gymnasium.make``) or many (``make_vec``).

    import gymnasium, sparsevis  # importing sparsevis registers the id
    env = gymnasium.make("sparsevis/AnymalB-v0", terrain="stairs", vx=0.6, transforms={"noise": {"std": 0.03}})
    envs = gymnasium.make_vec("sparsevis/AnymalB-v0", num_envs=16, vectorization_mode="vector_entry_point")

Both serve the batched TorchRL env (``sparsevis.envs.make_env``) behind its sensor pipeline
(``sparsevis.transforms.sensor_pipeline``; ``transforms`` is its config or a TorchRL
transform): observations ``{"proprio": [37], "rays": [n_rays]}`` (rays in metres, clipped to
the sensor range), actions ``[12]`` (joint-target offsets, clipped by the robot to
``±action_clip``), the task's reward, ``terminated`` on a fall and ``truncated`` at the time
limit. ``info`` holds ``base_pos``, ``command`` (vx, vy, psi_ref) and ``success``.
``FlattenObservation`` gives the layout of an exported policy (``sparsevis.export``).

The vector env steps all robots in one call, as the TorchRL env does (no sub-process per
robot). Autoreset follows Gymnasium 1.x (``metadata["autoreset_mode"]``):

- ``NEXT_STEP`` (the default, as ``SyncVectorEnv``): the step that ends an episode returns
  its last observation; the next step resets that robot, ignores its action and returns the
  first observation with reward 0 and both flags false. (That robot is stepped once more
  before its reset and the step is discarded: the batched env steps every robot together.
  Only ``env.terrain_levels`` bookkeeping can see that step.)
- ``SAME_STEP``: the step that ends an episode resets at once and returns the first
  observation; the last one is ``info["final_obs"]`` (``info["final_info"]`` its info), as
  TorchRL's ``step_and_maybe_reset`` does.

Seeding ``reset(seed=s)`` seeds robot ``i`` with ``s + i`` and a private generator of the
sensor noise and ablation (the global torch RNG is left alone).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import gymnasium
import numpy as np
import torch
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded
from torchrl.envs import Transform, TransformedEnv

from sparsevis import GYM_ENV_ID as ENV_ID  # noqa: F401 - registered by ``import sparsevis``; the public id
from sparsevis.schema.rules import check_rules, ruled

OBS_KEYS = ("proprio", "rays")
INFO_KEYS = ("base_pos", "command", "success")
AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)


@dataclass(frozen=True)
class GymOptions:
    """The keywords of the Gymnasium envs beyond :func:`make_torchrl_env`'s (checked by the
    schema's walker): they render nothing, and the vector env autoresets as ``AUTORESET_MODES``."""

    render_mode: Any = ruled(None, choices=(None,))
    autoreset_mode: str = ruled(AutoresetMode.NEXT_STEP.value, choices=tuple(m.value for m in AUTORESET_MODES))


def make_torchrl_env(
    num_envs: int,
    *,
    env_cfg: Mapping | None = None,
    terrain: str | None = None,
    vx=None,
    vy=None,
    episode_length_s: float | None = None,
    transforms: Mapping | Transform | None = None,
    seed: int = 0,
) -> TransformedEnv:
    """The batched env behind its sensor pipeline; ``None`` keeps ``env_cfg``'s value."""
    from sparsevis.envs import make_env
    from sparsevis.transforms import sensor_pipeline

    shortcuts = {"terrain": terrain, "vx": vx, "vy": vy, "episode_length_s": episode_length_s}
    env = make_env(env_cfg, seed=seed, num_envs=num_envs, **{k: v for k, v in shortcuts.items() if v is not None})
    pipeline = transforms if isinstance(transforms, Transform) else sensor_pipeline(transforms)
    return TransformedEnv(env, pipeline)


def _box(spec) -> spaces.Box:
    """The Box of one robot's entry of a batched TorchRL spec (Bounded or Unbounded)."""
    shape = tuple(spec.shape[1:])
    if not isinstance(spec, Bounded):
        return spaces.Box(-np.inf, np.inf, shape, np.float32)
    return spaces.Box(spec.space.low[0].numpy(), spec.space.high[0].numpy(), shape, np.float32)


def single_spaces(env: TransformedEnv) -> tuple[spaces.Dict, spaces.Box]:
    """(observation space, action space) of one robot."""
    obs = spaces.Dict({k: _box(env.observation_spec[k]) for k in OBS_KEYS})
    clip = float(env.base_env.config.robot.action_clip)
    act = spaces.Box(-clip, clip, tuple(env.action_spec.shape[1:]), np.float32)
    return obs, act


def _random_transforms(env: TransformedEnv) -> list[Transform]:
    return [t for t in env.transform.modules() if isinstance(t, Transform) and hasattr(t, "generator")]


class _Robots:
    """The TorchRL env with its own RNG for the sensor transforms; numpy in, numpy out."""

    def __init__(self, env: TransformedEnv):
        self.env = env
        self.generator = torch.Generator()
        for t in _random_transforms(env):
            t.generator = self.generator

    def seed(self, seed: int) -> None:
        self.env.set_seed(int(seed))
        self.generator.manual_seed(int(seed))

    def action_td(self, td: TensorDictBase, actions) -> TensorDictBase:
        """``td`` with ``actions`` as its action, refused (naming both shapes) unless they are one
        finite number per joint of each robot, as Gymnasium's checker asks of an env."""
        shape = tuple(self.env.action_spec.shape)
        try:
            a = np.asarray(actions, dtype=np.float32)
        except (TypeError, ValueError) as err:
            raise ValueError(f"action {actions!r} is not numbers: {err}") from None
        expected = shape[1:] if shape[0] == 1 else shape  # one robot: its [12]; a vector env: [n, 12]
        if a.shape != expected and a.shape != shape:
            raise ValueError(f"action of shape {a.shape}; expected {expected} (one target offset per joint)")
        if not np.isfinite(a).all():
            raise ValueError(f"action holds a NaN or inf: {a.tolist()}")
        return td.set("action", torch.as_tensor(a).reshape(shape))

    @staticmethod
    def obs(td: TensorDictBase) -> dict[str, np.ndarray]:
        return {k: td.get(k).numpy().copy() for k in OBS_KEYS}

    @staticmethod
    def info(td: TensorDictBase) -> dict[str, np.ndarray]:
        return {
            "base_pos": td.get("base_pos").numpy().copy(),
            "command": td.get(("task", "command")).numpy().copy(),
            "success": td.get("success").numpy()[..., 0].copy(),
        }

    @staticmethod
    def flags(td: TensorDictBase) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (
            td.get("reward").numpy()[:, 0].astype(np.float64),
            td.get("terminated").numpy()[:, 0].copy(),
            td.get("truncated").numpy()[:, 0].copy(),
        )


class AnymalBEnv(gymnasium.Env):
    """One ANYmal B (``gymnasium.make(ENV_ID, ...)``); keywords as :func:`make_torchrl_env`."""

    metadata = {"render_modes": []}

    def __init__(self, *, render_mode: str | None = None, seed: int = 0, **kwargs: Any):
        check_rules(GymOptions, {"render_mode": render_mode}, "AnymalBEnv")
        self._robots = _Robots(make_torchrl_env(1, seed=seed, **kwargs))
        self.observation_space, self.action_space = single_spaces(self._robots.env)
        self._td: TensorDictBase | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._robots.seed(seed)
        self._td = self._robots.env.reset()
        return self._one(self._robots.obs(self._td)), self._one(self._robots.info(self._td))

    def step(self, action):
        if self._td is None:
            raise RuntimeError("call reset() before step()")
        self._td = self._robots.env.step(self._robots.action_td(self._td, action))["next"]
        reward, terminated, truncated = self._robots.flags(self._td)
        return (
            self._one(self._robots.obs(self._td)),
            float(reward[0]),
            bool(terminated[0]),
            bool(truncated[0]),
            self._one(self._robots.info(self._td)),
        )

    @staticmethod
    def _one(batch: dict) -> dict:
        return {k: (v[0].item() if v[0].ndim == 0 else v[0]) for k, v in batch.items()}

    def close(self):
        if self._robots.env is not None and not self._robots.env.is_closed:
            self._robots.env.close()
        super().close()


class AnymalBVectorEnv(VectorEnv):
    """``num_envs`` robots of one batched env (``gymnasium.make_vec(ENV_ID, num_envs=n,
    vectorization_mode="vector_entry_point", ...)``); keywords as :func:`make_torchrl_env`,
    plus ``autoreset_mode`` (``NEXT_STEP`` or ``SAME_STEP``, an ``AutoresetMode`` or its value)."""

    def __init__(
        self,
        num_envs: int = 1,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        seed: int = 0,
        **kwargs: Any,
    ):
        mode = AutoresetMode(autoreset_mode)
        check_rules(GymOptions, {"render_mode": render_mode, "autoreset_mode": mode.value}, "AnymalBVectorEnv")
        self.metadata = {"render_modes": [], "autoreset_mode": mode}
        self.render_mode = None
        self._robots = _Robots(make_torchrl_env(num_envs, seed=seed, **kwargs))
        self.num_envs = int(num_envs)
        self.single_observation_space, self.single_action_space = single_spaces(self._robots.env)
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self._td: TensorDictBase | None = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        if isinstance(seed, (list, tuple)):  # robot i is seeded with seed + i: one seed for all
            seed = seed[0]
        super().reset(seed=seed)
        if seed is not None:
            self._robots.seed(seed)
        self._td = self._robots.env.reset()
        self._autoreset[:] = False
        return self._robots.obs(self._td), self._infos(self._td)

    def step(self, actions):
        if self._td is None:
            raise RuntimeError("call reset() before step()")
        env, robots = self._robots.env, self._robots
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP:
            stepped, self._td = env.step_and_maybe_reset(robots.action_td(self._td, actions))
            nxt = stepped.get("next")
            reward, terminated, truncated = robots.flags(nxt)
            done = terminated | truncated
            infos = self._infos(self._td)
            final_obs, final_info = robots.obs(nxt), robots.info(nxt)
            for i in np.flatnonzero(done):
                infos = self._add_info(
                    infos,
                    {
                        "final_obs": {k: v[i] for k, v in final_obs.items()},
                        "final_info": {k: v[i] for k, v in final_info.items()},
                    },
                    i,
                )
            return robots.obs(self._td), reward, terminated, truncated, infos
        nxt = env.step(robots.action_td(self._td, actions))["next"]
        reward, terminated, truncated = robots.flags(nxt)
        reset = self._autoreset.copy()
        if reset.any():  # the robots whose episode ended on the previous step start anew
            fresh = env.reset(TensorDict({"_reset": torch.from_numpy(reset)[:, None]}, batch_size=env.batch_size))
            mask = torch.from_numpy(reset)
            nxt = nxt.clone()
            for key in (*OBS_KEYS, "base_pos", "success", ("task", "command")):
                value = nxt.get(key)
                rows = mask.reshape(-1, *([1] * (value.ndim - 1)))
                nxt.set(key, torch.where(rows, fresh.get(key), value))
            reward[reset], terminated[reset], truncated[reset] = 0.0, False, False
        self._td = nxt
        self._autoreset = terminated | truncated
        return robots.obs(nxt), reward, terminated, truncated, self._infos(nxt)

    def _infos(self, td: TensorDictBase) -> dict:
        infos = self._robots.info(td)
        infos.update({f"_{k}": np.ones(self.num_envs, dtype=bool) for k in list(infos)})
        return infos

    def close_extras(self, **kwargs):
        if not self._robots.env.is_closed:
            self._robots.env.close()
