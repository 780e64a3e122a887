"""``WarpLocomotionEnv``: the locomotion task for ``num_envs`` worlds of one MuJoCo Warp model.

The composer Task still defines the task: one ``composer.Environment`` is built with the CPU
factory code (``build_composer_env``), and its compiled model (robot, terrain geom pool, ray
origin site) and its Task's index arrays and settings are what this env steps, with
``mujoco_warp`` on one device (``"cpu"`` for tests, ``"cuda:0"``):

- the model and data on the device, their torch views, the sub-steps and the ray casts:
  ``device.py`` (``DeviceWorlds``);
- terrain: every world has its own rows of the pool's geom fields (``terrain.py``); a reset
  draws a new terrain for its worlds on the host (``episodes.py``, the Task's draws) and writes
  it into those rows (``episode_rows.py``), never recompiling;
- physics: the targets of ``AnymalB.joint_targets`` into ``ctrl``, then dm_control's order
  of sub-steps (``step2``, ``step`` x (n_sub - 1), ``step1``) so that the derived quantities
  (kinematics, contacts) belong to the new state, as in the CPU env; on CUDA the sub-steps are
  one captured CUDA graph;
- measurement: what it reads of the worlds (``reading.py``), then the reward, falls,
  success and divergence (``measure.py``), rays (``mujoco_warp.rays`` on the terrain group),
  time limit: tensors on the device, read zero-copy (``wp.to_torch``); the per-world episode
  state and output buffers are ``episode_rows.py``'s.

Keys and specs are ``LocomotionEnv``'s (``specs.py``, shared with ``batched.py``). Divergence: a non-finite state or a
runaway base (``runaway.py``) ends the episode as ``diverged`` (terminated, reward 0,
observation zeroed); MJWarp raises no MuJoCo warnings, so non-finite values stand for them.
"""

from __future__ import annotations

import time
from typing import Mapping

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import EnvBase

from sparsevis.envs.terrain_levels import LevelsConfig, TerrainLevels, levels_config
from sparsevis.envs.warp import measure as M
from sparsevis.envs.warp.device import BATCHED_GEOM_FIELDS, DeviceWorlds, import_warp
from sparsevis.envs.warp.episode_rows import episode_state, output_buffers, write_episodes
from sparsevis.envs.warp.episodes import WorldEpisodes
from sparsevis.envs.warp.reading import raw_state
from sparsevis.schema import EnvConfig, check_rules, retyped
from sparsevis.schema.env import StartLevels, start_levels_view

__all__ = ["BATCHED_GEOM_FIELDS", "WarpLocomotionEnv", "make_warp_env"]


def _warp_settings(env_cfg: EnvConfig | Mapping, num_envs: int | None) -> EnvConfig:
    """The Warp env's checked config: ``env_cfg`` with ``backend="warp"`` (and ``num_envs``), so
    that EnvConfig's relations refuse what this backend cannot do yet (the privileged
    observation, the costs that read the ground under the hips). A checked ``EnvConfig`` of
    that backend and size is used as it is (``make_env``'s); anything else is checked here
    (a config saved before a key existed gets its default)."""
    worlds = {} if num_envs is None else {"num_envs": int(num_envs)}
    if isinstance(env_cfg, EnvConfig) and env_cfg.backend == "warp" and num_envs in (None, env_cfg.num_envs):
        return env_cfg
    return retyped(EnvConfig, env_cfg, "env", {"backend": "warp", **worlds})


def _world_levels(
    levels: LevelsConfig | None, episode_length_s: float, i: int, initial_levels, seed: int
) -> TerrainLevels | None:
    """World ``i``'s ``TerrainLevels`` from ``levels`` (``env.terrain_levels``, typed once for
    every world), seeded ``seed + i`` and started from row ``i`` of ``initial_levels`` as
    sub-environment ``i`` of the CPU env is; None without terrain levels."""
    if levels is None:
        return None
    initial = None if initial_levels is None else initial_levels[i]
    return TerrainLevels(levels, episode_length_s=episode_length_s, initial=initial, seed=seed + i)


class WarpLocomotionEnv(EnvBase):
    """Batched TorchRL env of the sparse-ray task on MuJoCo Warp (batch ``[num_envs]``).

    Args:
        env_cfg: the env config: an ``EnvConfig`` or a mapping in ``default_env_config()``'s
            layout (checked here, with ``backend="warp"``).
        num_envs: worlds; default ``env_cfg``'s ``num_envs``.
        seed: world i draws its episodes from ``RandomState(seed + i)``, as sub-env i of the
            CPU env does, so both start every episode alike.
        device: ``"cpu"`` (Warp's CPU device, for tests) or a CUDA device; the tensors of the
            TensorDicts live there.
        task_sampler: draws each episode's terrain and command; by default ``env.task``.
        initial_levels: ``[num_envs, len(TERRAIN_KINDS)]`` start levels (with terrain levels).
        nconmax, njmax: MJWarp's contact and constraint capacity per world (defaults sized
            for a fallen robot on stairs).
        cuda_graph: capture the physics sub-steps in a CUDA graph (CUDA only; default on).
    """

    def __init__(
        self,
        env_cfg: EnvConfig | Mapping,
        num_envs: int | None = None,
        seed: int = 0,
        device="cpu",
        task_sampler=None,
        initial_levels=None,
        nconmax: int = 48,
        njmax: int = 128,
        cuda_graph: bool = True,
    ):
        from sparsevis.envs.composer_env import build_composer_env
        from sparsevis.envs.env_config import sampler_from_config

        import_warp()  # the optional extra's message before any work
        settings = _warp_settings(env_cfg, num_envs)
        check_rules(StartLevels, {"env": start_levels_view(settings), "initial_levels": initial_levels})
        n = settings.num_envs
        device = torch.device(device)
        super().__init__(device=device, batch_size=torch.Size([n]))
        #: The env's checked config (``EnvConfig``, ``backend="warp"``).
        self.config = settings
        sampler = task_sampler if task_sampler is not None else sampler_from_config(settings.task)
        # The task's definition: one composer env (its model, its Task's layout and settings).
        self._composer = build_composer_env(settings, sampler, seed)
        task = self._composer.task
        physics = self._composer.physics
        self.mj_model = physics.model.ptr
        self._task = task
        robot = task.robot
        levels = None if settings.terrain_levels is None else levels_config(settings.terrain_levels)
        self._worlds = [
            WorldEpisodes(
                settings,
                sampler,
                seed + i,
                robot.nominal_pose,
                _world_levels(levels, settings.episode_length_s, i, initial_levels, seed),
            )
            for i in range(n)
        ]
        self._n_sub = int(round(settings.control_dt / settings.physics_dt))
        self._max_steps = int(round(settings.episode_length_s / settings.control_dt))
        self.n_rays = settings.sensor.n_rays
        self._pool_ids = np.asarray(physics.bind(task._arena.box_geoms).element_id)
        self._max_boxes = len(self._pool_ids)

        # -- the model on the device (device.py) ----------------------------------------------
        self._dev = DeviceWorlds(
            self.mj_model, n, device, self.n_rays, task._fan._geomgroup, self._n_sub, nconmax, njmax, cuda_graph
        )
        self.wp_model, self.wp_data, self._v = self._dev.model, self._dev.data, self._dev.views
        self._con_index = torch.arange(self._v["con_geom"].shape[0], device=device)

        self._take_task_layout(task, robot, settings, device)

        # -- per-world episode state and the outputs (episode_rows.py) -----------------------
        self._st = episode_state(n, self._max_boxes, self._n_feet, device)
        self._out = output_buffers(n, self.n_rays, device)
        self.privileged = False  # what make_specs reads of it
        # The specs are LocomotionEnv's, built by the same code (specs.py).
        from sparsevis.envs.specs import make_specs

        make_specs(self, n)
        #: ``{}`` to accumulate seconds per part of ``_step`` (bench); None records nothing.
        self.step_times: dict[str, float] | None = None

    def _take_task_layout(self, task, robot, settings: EnvConfig, dev: torch.device) -> None:
        """The Task's index layout, contact masks and settings, as tensors on ``dev``."""
        self._q0, self._v0 = task._qpos_adr, task._qvel_adr
        long = lambda a: torch.as_tensor(np.array(a), dtype=torch.long, device=dev)  # noqa: E731
        self._joint_qpos, self._joint_qvel = long(task._joint_qpos), long(task._joint_qvel)
        self._act_ids = long(task._act_ids)
        self._base_id, self._site_id = task._base_id, task._site_id
        self._height_bodies = long(task._height_bodies)
        self._pool_t = long(self._pool_ids)
        self._is_terrain = torch.as_tensor(task._is_terrain, device=dev)
        self._fatal_pair = torch.as_tensor(task._fatal_pair, device=dev)
        # geom -> body slot for the collision count (penalised geoms only), geom -> foot slot
        nbody = self.mj_model.nbody
        body_slot = np.where(task._is_penalised, task._geom_body, -1)
        self._n_bodies = nbody
        self._body_slot = long(body_slot)
        self._any_penalised = task._any_penalised
        self._n_feet = len(task._foot_geoms)
        self._foot_slot = long(task._foot_slot)
        self._track_feet = task._track_feet
        self._coeffs = dict(task._reward_cfg)
        self._fall_penalty = task.fall_penalty
        self._control_dt = task._control_dt
        self._cos_max_tilt = task._cos_max_tilt
        self._min_base_height = float(task._termination["min_base_height"])
        fan = task._fan
        self._dirs_body = torch.as_tensor(fan.directions_body, dtype=torch.float32, device=dev)
        self._max_distance = fan.max_distance
        self._nominal = torch.as_tensor(robot.nominal_pose, dtype=torch.float32, device=dev)
        self._action_scale, self._action_clip = robot._action_scale, robot._action_clip
        self._spawn_height = settings.spawn_height
        from sparsevis.envs.runaway import runaway_limits

        self._runaway = runaway_limits(settings)

    reward_term_names = property(lambda self: _reward_term_names())

    # -- public helpers -------------------------------------------------------------------
    @property
    def worlds(self):
        """Each world's host side (``WorldEpisodes``: random state, levels, episode)."""
        return self._worlds

    @property
    def composer_env(self):
        """The composer env whose model and Task this env steps (not stepped itself)."""
        return self._composer

    def set_state(self, qpos, qvel, qacc_warmstart=None) -> None:
        """Write every world's full state (``(W, nq)``, ``(W, nv)``, e.g. a CPU env's ``MjData``)
        and recompute what depends on it (``step1``: kinematics, contacts), as after a control
        step; ``qacc_warmstart`` (W, nv) seeds the solver as MuJoCo's own would be."""
        self._dev.set_state(qpos, qvel, qacc_warmstart)

    def set_task_sampler(self, sampler) -> None:
        for w in self._worlds:
            w.sampler = sampler

    # -- device plumbing (device.py) ----------------------------------------------------------
    def _stream(self):
        return self._dev.stream()

    def _physics(self) -> None:
        self._dev.physics()

    # -- terrain and episodes -----------------------------------------------------------------
    def _write_episodes(self, idx: np.ndarray) -> None:
        write_episodes(self, idx)

    # -- measurement ---------------------------------------------------------------------------
    def _raw_state(self) -> dict:
        return raw_state(self)

    def _cast_rays(self, pos_site: torch.Tensor, rot: torch.Tensor) -> torch.Tensor:
        dist, geomid = self._dev.cast_rays(pos_site, M.ray_directions(self._dirs_body, rot))
        return M.ray_readings(dist, geomid, self._max_distance)

    # -- TorchRL API ----------------------------------------------------------------------------
    def _output(self) -> TensorDict:
        from sparsevis.envs.specs import output_tensordict

        return output_tensordict(self._out, lambda t: t.clone(), self.batch_size, self.device)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        n = self.batch_size[0]
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(-1).to(self.device)
        else:
            mask = torch.ones(n, dtype=torch.bool, device=self.device)
        with self._stream():
            idx = torch.nonzero(mask).reshape(-1).cpu().numpy()
            if len(idx):
                # what the level rules read of each ending episode
                ended = torch.cat([self._st["fallen"][:, None].float(), self._out["base_pos"][:, :2]], 1)[idx].cpu()
                for j, i in enumerate(idx):
                    w = self._worlds[i]
                    w.fell, w.last_x, w.last_y = bool(ended[j, 0]), float(ended[j, 1]), float(ended[j, 2])
                self._dev.reset_data(mask)
                self._write_episodes(idx)
                self._dev.step1()  # kinematics and contacts of the new states (a repeat for the other worlds)
                self._observe(mask, reset=True)
            td = self._output()
            for key in ("done", "terminated", "truncated"):
                td.set(key, torch.zeros((n, 1), dtype=torch.bool, device=self.device))
        return td

    def _observe(self, rows: torch.Tensor, reset: bool = False):
        """Measure every world; write the observation of worlds ``rows`` (bool mask)."""
        s = self._raw_state()
        batch = M.measure(s, self._coeffs, self._control_dt)
        fallen = M.fall_test(
            s["pos"], s["rot"], s["fatal"], s["surface_min"], self._cos_max_tilt, self._min_base_height
        )
        rays = self._cast_rays(self._v["site_xpos"][:, self._site_id], s["rot"])
        out = self._out
        r = rows[:, None]
        out["proprio"].copy_(torch.where(r, batch["proprio"], out["proprio"]))
        out["rays"].copy_(torch.where(r, rays.to(torch.float32), out["rays"]))
        out["base_pos"].copy_(torch.where(r, s["pos"], out["base_pos"]))
        yaw_ref = batch["yaw"] + batch["yaw_error"]
        out["command"][:, 2] = torch.where(rows, yaw_ref, out["command"][:, 2])
        return s, batch, fallen

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        clock = time.perf_counter
        t_start = clock()
        st, out = self._st, self._out
        with self._stream():
            a = tensordict.get("action").to(self.device, torch.float32)
            targets = self._nominal + self._action_scale * torch.clamp(a, -self._action_clip, self._action_clip)
            self._v["ctrl"][:, self._act_ids] = targets
            t_physics = clock()
            self._physics()
            if self.step_times is not None and self.device.type == "cuda":
                torch.cuda.synchronize(self.device)
            t_physics = clock() - t_physics
            diverged = M.diverged(self._v["qpos"], self._v["qvel"], self._q0, self._v0, self._runaway)
            live = ~diverged
            s, batch, fallen = self._observe(live)
            fallen = fallen & live
            # record_step: the swing clock, the fall, the goal line
            st["air_time"].copy_(torch.where(live[:, None], batch["air_time_next"].float(), st["air_time"]))
            st["last_foot_contact"].copy_(torch.where(live[:, None], s["foot_contact"], st["last_foot_contact"]))
            st["fallen"].copy_(torch.where(live, fallen, st["fallen"]))
            st["reached"] |= live & (s["pos"][:, 0] >= st["goal_x"])
            st["steps"] += live.long()
            terms = torch.where(live[:, None], batch["terms"].float(), torch.zeros_like(out["terms"]))
            out["terms"].copy_(terms)
            reward = terms.sum(dim=-1) + torch.where(fallen, self._fall_penalty, 0.0)
            zero_obs = diverged[:, None]
            out["proprio"].masked_fill_(zero_obs, 0.0)
            out["rays"].masked_fill_(zero_obs, 0.0)
            out["success"][:, 0] = st["reached"] & ~st["fallen"] & live
            out["diverged"][:, 0] = diverged
            terminated = (diverged | fallen)[:, None]
            truncated = (live & ~fallen & (st["steps"] >= self._max_steps))[:, None]
            td = self._output()
            td.set("reward", reward[:, None].to(torch.float32))
            td.set("terminated", terminated)
            td.set("truncated", truncated)
            td.set("done", terminated | truncated)
        if self.step_times is not None:
            times = self.step_times
            times["physics"] = times.get("physics", 0.0) + t_physics
            times["env_other"] = times.get("env_other", 0.0) + clock() - t_start - t_physics
        return td

    def _set_seed(self, seed: int | None) -> None:
        seed = 0 if seed is None else int(seed)
        for i, w in enumerate(self._worlds):
            w.random_state.seed(seed + i)

    def close(self, *, raise_if_closed: bool = True):
        if self._composer is not None:
            self._composer.close()
            self._composer = None
        super().close(raise_if_closed=raise_if_closed)


def len_proprio() -> int:
    from sparsevis.envs.task import PROPRIO_DIM

    return PROPRIO_DIM


def _reward_term_names():
    from sparsevis.envs.task import REWARD_TERM_NAMES

    return REWARD_TERM_NAMES


def make_warp_env(
    env_cfg: Mapping | None = None, *, num_envs: int | None = None, seed: int = 0, device="cpu", **kwargs
) -> WarpLocomotionEnv:
    """``WarpLocomotionEnv`` from an env config (the paper's defaults when omitted)."""
    from sparsevis.envs.env_config import default_env_config

    return WarpLocomotionEnv(
        default_env_config() if env_cfg is None else env_cfg, num_envs=num_envs, seed=seed, device=device, **kwargs
    )
