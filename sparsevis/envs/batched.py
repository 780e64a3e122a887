"""Many composer environments stepped in one process, served as one TorchRL env
(``LocomotionEnv``, batch ``[num_envs]``): the Task's semantics, TorchRL's done flags and one
TensorDict per step. The done flags, the fast path that replays composer's step for all robots
at once, and the keys: docs/env.md, *Many robots as one TorchRL env*."""

from __future__ import annotations

import time
from typing import Sequence

import mujoco
import numpy as np
import torch
from dm_control import composer
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import EnvBase

from sparsevis.envs.measurement import measure_tasks
from sparsevis.envs.observations import cast_rays, privileged_observation
from sparsevis.envs.privileged import PRIVILEGED_DIM
from sparsevis.envs.rewards import step_reward
from sparsevis.envs.composer_env import build_composer_env
from sparsevis.envs.runaway import is_runaway, runaway_limits
from sparsevis.envs.specs import N_ACTIONS, make_specs, output_tensordict
from sparsevis.envs.task import PROPRIO_DIM, REWARD_TERM_NAMES, LocomotionTask
from sparsevis.envs.task_spec import TaskSampler
from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.schema import EnvConfig, check_rules
from sparsevis.schema.env import StartLevels, start_levels_view

__all__ = ["N_ACTIONS", "LocomotionEnv", "build_composer_env"]

_TERRAIN_INDEX = {kind: k for k, kind in enumerate(TERRAIN_KINDS)}
_QPOS, _QVEL, _QACC, _CTRL = (
    int(w)
    for w in (
        mujoco.mjtWarning.mjWARN_BADQPOS,
        mujoco.mjtWarning.mjWARN_BADQVEL,
        mujoco.mjtWarning.mjWARN_BADQACC,
        mujoco.mjtWarning.mjWARN_BADCTRL,
    )
)


class LocomotionEnv(EnvBase):
    """Batched TorchRL environment of the sparse-ray locomotion task.

    Args:
        cfg: the env config, checked (``make_env`` builds it).
        task_sampler: draws each episode's terrain kind and command.
        seed: seeds sub-environment ``i`` with ``seed + i``.
        device: torch device of the output tensors.
        initial_levels: ``[num_envs, len(TERRAIN_KINDS)]`` terrain levels to start from (the
            ``("task", "levels")`` of an earlier env); ``None``: the config's start levels.
    """

    def __init__(self, cfg: EnvConfig, task_sampler: TaskSampler, seed: int = 0, device="cpu", initial_levels=None):
        n = cfg.num_envs
        super().__init__(device=device, batch_size=torch.Size([n]))
        #: The env's checked config (``EnvConfig``).
        self.config = cfg
        check_rules(StartLevels, {"env": start_levels_view(cfg), "initial_levels": initial_levels})
        self._envs = [
            build_composer_env(cfg, task_sampler, seed + i, None if initial_levels is None else initial_levels[i])
            for i in range(n)
        ]
        self._tasks = [e.task for e in self._envs]
        #: ``{}`` to accumulate the seconds ``_step`` spends in physics, ray casting and the
        #: rest of the step (``sparsevis.bench``); ``None``, the default, records nothing.
        self.step_times: dict[str, float] | None = None
        task = self._tasks[0]
        for hook in ("before_substep", "after_substep"):
            if getattr(type(task), hook) is not getattr(composer.Task, hook):
                raise TypeError(
                    f"{type(task).__name__}.{hook} is defined: the batched fast path "
                    "steps physics without sub-step hooks"
                )
        for entity in task.root_entity.iter_entities():
            for hook in ("initialize_episode", "before_step", "after_step", "before_substep", "after_substep"):
                if getattr(type(entity), hook) is not getattr(composer.Entity, hook):
                    raise TypeError(
                        f"entity {type(entity).__name__} defines {hook}: the batched fast "
                        "path calls only the Task's hooks"
                    )
        self._n_sub = int(round(cfg.control_dt / cfg.physics_dt))
        # The time limit in control steps: physics time is a float sum of physics_dt and
        # 400 x 0.0025 s is 0.99999999999999, one step short of 1.0 s.
        self._max_steps = int(round(cfg.episode_length_s / cfg.control_dt))
        self._steps = np.zeros(n, dtype=np.int64)
        self._warnings = np.zeros(n, dtype=np.int64)  # MuJoCo's instability warnings so far
        self._runaway = runaway_limits(cfg)
        self.n_rays = cfg.sensor.n_rays
        self.privileged = cfg.privileged_obs
        self._make_specs(n)
        self._buffers = {
            "proprio": np.zeros((n, PROPRIO_DIM), np.float32),
            "rays": np.zeros((n, self.n_rays), np.float32),
            "base_pos": np.zeros((n, 3), np.float32),
            "terrain": np.zeros((n, 1), np.int64),
            "command": np.zeros((n, 3), np.float32),
            "goal_x": np.zeros((n, 1), np.float32),
            "level": np.full((n, 1), -1, np.int64),
            "levels": np.full((n, len(TERRAIN_KINDS)), -1, np.int64),
            "obstacle_height": np.full((n, 1), np.nan, np.float32),
            "success": np.zeros((n, 1), bool),
            "diverged": np.zeros((n, 1), bool),
            "terms": np.zeros((n, len(REWARD_TERM_NAMES)), np.float32),
        }
        if self.privileged:
            self._buffers["privileged"] = np.zeros((n, PRIVILEGED_DIM), np.float32)

    # -- public helpers -------------------------------------------------------------------
    @property
    def composer_envs(self) -> Sequence[composer.Environment]:
        """The sub-environments (for evaluation, rendering and tests)."""
        return self._envs

    @property
    def tasks(self) -> Sequence[LocomotionTask]:
        return list(self._tasks)

    def set_task_sampler(self, sampler: TaskSampler) -> None:
        """Sampler of the next episodes of every sub-environment (curriculum stage change)."""
        for e in self._envs:
            e.task.set_task_sampler(sampler)

    # -- specs (specs.py) -------------------------------------------------------------------
    def _make_specs(self, n: int) -> None:
        make_specs(self, n)

    # -- stepping -------------------------------------------------------------------------
    @staticmethod
    def _instability_warnings(d) -> int:
        """Count of MuJoCo's invalid-state warnings (NaN/huge qpos, qvel, qacc, ctrl), which
        make ``Physics.check_invalid_state`` raise; MuJoCo resets such a state itself. (The
        other warnings it counts -- buffer sizes, inertia -- cannot arise on a step here.)"""
        w = d.warning.number
        return int(w[_QPOS] + w[_QVEL] + w[_QACC] + w[_CTRL])

    def _write(self, i: int, env: composer.Environment, obs, diverged: bool = False) -> None:
        buf, task = self._buffers, env.task  # task.state: the step's or the reset's measurement
        keys = ("proprio", "rays", "privileged") if self.privileged else ("proprio", "rays")
        for key in keys:
            buf[key][i] = 0.0 if diverged else obs[key]
        state = task.state or None
        if state is not None and not diverged:
            buf["base_pos"][i] = state["base_pos"]
        draw = task.draw
        buf["terrain"][i, 0] = _TERRAIN_INDEX[draw.terrain]
        yaw_ref = (state["yaw"] + state["yaw_error"]) if state is not None and not diverged else draw.yaw_ref
        buf["command"][i] = (draw.vx, draw.vy, yaw_ref)
        buf["goal_x"][i, 0] = task.goal_x
        buf["level"][i, 0] = task.terrain_level
        buf["levels"][i] = task.terrain_levels
        buf["obstacle_height"][i, 0] = task.obstacle_height
        buf["success"][i, 0] = task.success and not diverged
        buf["diverged"][i, 0] = diverged

    def _output(self) -> TensorDict:
        take = lambda a: torch.from_numpy(a.copy())  # noqa: E731
        return output_tensordict(self._buffers, take, self.batch_size, self.device, self.privileged)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(-1).cpu().numpy()
        for i, env in enumerate(self._envs):
            if mask is None or mask[i]:
                physics, task = env.physics, env.task
                # Physics.reset_context without its first mj_forward, which initialize_episode
                # overwrites anyway: reset data, initialise the episode, forward once.
                mujoco.mj_resetData(physics.model.ptr, physics.data.ptr)
                task.initialize_episode(physics, env.random_state)
                physics.after_reset()
                proprio, rays = task.observe(physics)  # also the task's state: the reset's measurement
                obs = {"proprio": proprio, "rays": rays}
                if self.privileged:
                    obs["privileged"] = privileged_observation([task], [task.state])[0]
                self._steps[i] = 0
                self._warnings[i] = self._instability_warnings(physics.data.ptr)
                self._buffers["terms"][i] = 0.0
                self._write(i, env, obs)
        td = self._output()
        n = self.batch_size
        for key in ("done", "terminated", "truncated"):
            td.set(key, torch.zeros((*n, 1), dtype=torch.bool))
        return td

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        clock = time.perf_counter
        t_start = clock()
        actions = tensordict.get("action").detach().cpu().numpy().astype(np.float64)
        tasks, n_sub = self._tasks, self._n_sub
        # Task.before_step for every robot: the action -> PD-target map once for the batch.
        targets = tasks[0].robot.joint_targets(actions)
        t_physics = clock()
        for i, task in enumerate(tasks):
            m, d = task.mj_model, task.mj_data
            task.set_joint_targets(targets[i])
            mujoco.mj_step2(m, d)
            if n_sub > 1:
                mujoco.mj_step(m, d, n_sub - 1)
            mujoco.mj_step1(m, d)
        t_physics = clock() - t_physics
        warnings = np.array([self._instability_warnings(t.mj_data) for t in tasks])
        # MuJoCo's own warnings, or a finite state beyond physical bounds (envs/runaway.py).
        diverged = (warnings > self._warnings) | np.array(
            [is_runaway(t.mj_data.qpos, t.mj_data.qvel, self._runaway) for t in tasks]
        )
        self._warnings = warnings
        buf = self._buffers
        n = len(tasks)
        reward = np.zeros((n, 1), np.float32)
        terminated = diverged[:, None].copy()
        truncated = np.zeros((n, 1), bool)
        for i in np.flatnonzero(diverged):
            buf["terms"][i] = 0.0
            self._write(i, self._envs[i], None, diverged=True)
        stepped = np.flatnonzero(~diverged)
        t_rays = 0.0
        if len(stepped):
            # The Task's quantities, after_step, reward and termination for all robots at once:
            # measured once, each task handed its row.
            live = [tasks[i] for i in stepped]
            measured = measure_tasks(live)
            batch, states = measured.quantities, measured.rows()
            fallen = batch["fallen"]
            for task, state in zip(live, states):
                task.record_step(state)
            self._steps[stepped] += 1
            reward[stepped, 0] = step_reward(batch["terms"], fallen, live[0].fall_penalty)
            terminated[stepped, 0] = fallen  # a fall ends with discount 0 (Task.get_discount)
            truncated[stepped, 0] = ~fallen & (self._steps[stepped] >= self._max_steps)
            t_rays = clock()
            rays = cast_rays(live)
            t_rays = clock() - t_rays
            buf["proprio"][stepped] = measured.proprio
            buf["rays"][stepped] = rays
            if self.privileged:
                buf["privileged"][stepped] = privileged_observation(live, states)
            buf["base_pos"][stepped] = batch["base_pos"]
            buf["command"][stepped, 2] = batch["yaw"] + batch["yaw_error"]  # psi_ref moves with yaw_lead
            buf["terms"][stepped] = batch["terms"]
            buf["success"][stepped, 0] = np.array([t.success for t in live])
            buf["diverged"][stepped, 0] = False
        td = self._output()
        td.set("reward", torch.from_numpy(reward))
        td.set("terminated", torch.from_numpy(terminated))
        td.set("truncated", torch.from_numpy(truncated))
        td.set("done", torch.from_numpy(terminated | truncated))
        if self.step_times is not None:
            times = self.step_times
            times["physics"] = times.get("physics", 0.0) + t_physics
            times["rays"] = times.get("rays", 0.0) + t_rays
            times["env_other"] = times.get("env_other", 0.0) + clock() - t_start - t_physics - t_rays
        return td

    def _set_seed(self, seed: int | None) -> None:
        seed = 0 if seed is None else int(seed)
        for i, env in enumerate(self._envs):
            env.random_state.seed(seed + i)

    def close(self, *, raise_if_closed: bool = True):
        for env in self._envs:
            env.close()
        self._envs = []
        super().close(raise_if_closed=raise_if_closed)
