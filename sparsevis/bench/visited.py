"""Physics on the states a run visits: record each robot's state before every control step
of a collection, then re-step exactly those states with raw ``mj_step``.

A standing robot costs a third of what a falling, flailing or walking one does (more
contacts, more solver iterations), so raw-physics figures taken on a standing robot are
not the physics that training pays for. ``VisitedStates`` attaches to a batched env
(``LocomotionEnv``): at every reset it snapshots each reset robot's compiled model (with
that episode's terrain), at every step it records the robot's full integration state and
the PD targets the step applies. ``restep`` replays every record for ``n_sub`` physics
steps on its episode's model and returns the seconds spent in ``mj_step`` alone.
"""

from __future__ import annotations

import copy
import time
from typing import Mapping

import mujoco
import numpy as np

STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION  # qpos, qvel, act, warmstart, ctrl, time, ...


class VisitedStates:
    """Records the states a ``LocomotionEnv`` steps through (until ``detach``)."""

    def __init__(self, env):
        self._env = env
        self._tasks = env.tasks
        self.models: list[mujoco.MjModel] = []  # one snapshot per recorded episode
        self._episode_model = [self._snapshot(t) for t in self._tasks]
        self.records: list[tuple[int, np.ndarray, np.ndarray]] = []  # (model, state, targets)
        self._step, self._reset = env._step, env._reset
        env._step, env._reset = self._recording_step, self._recording_reset

    def detach(self) -> None:
        self._env._step, self._env._reset = self._step, self._reset

    def _snapshot(self, task) -> int:
        self.models.append(copy.copy(task._m))
        return len(self.models) - 1

    def _recording_reset(self, tensordict=None, **kwargs):
        out = self._reset(tensordict, **kwargs)
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(-1).cpu().numpy()
        for i, task in enumerate(self._tasks):
            if mask is None or mask[i]:
                self._episode_model[i] = self._snapshot(task)
        return out

    def _recording_step(self, tensordict):
        actions = tensordict.get("action").detach().cpu().numpy().astype(np.float64)
        targets = self._tasks[0].robot.joint_targets(actions)
        for i, task in enumerate(self._tasks):
            model = self.models[self._episode_model[i]]
            state = np.empty(mujoco.mj_stateSize(model, STATE_SPEC))
            mujoco.mj_getState(task._m, task._d, state, STATE_SPEC)
            self.records.append((self._episode_model[i], state, targets[i].copy()))
        return self._step(tensordict)

    def restep(
        self, n_sub: int, options: Mapping[str, float] | None = None, act_ids: np.ndarray | None = None
    ) -> tuple[float, np.ndarray]:
        """Seconds of raw ``mj_step`` (``n_sub`` per record) over every record, and the
        states they end in (``(n_records, nq + nv)``). ``options`` sets ``MjModel.opt``
        fields (e.g. ``{"tolerance": 1e-5}``) on copies of the snapshots first."""
        models = self.models
        if options:
            models = [copy.copy(m) for m in models]
            for m in models:
                for key, value in options.items():
                    setattr(m.opt, key, value)
        datas = [mujoco.MjData(m) for m in models]
        ids = act_ids if act_ids is not None else self._tasks[0]._act_ids
        out = np.empty((len(self.records), models[0].nq + models[0].nv))
        seconds = 0.0
        for k, (j, state, targets) in enumerate(self.records):
            m, d = models[j], datas[j]
            mujoco.mj_setState(m, d, state, STATE_SPEC)
            d.ctrl[ids] = targets
            t = time.perf_counter()
            mujoco.mj_step(m, d, n_sub)
            seconds += time.perf_counter() - t
            out[k, : m.nq], out[k, m.nq :] = d.qpos, d.qvel
        return seconds, out
