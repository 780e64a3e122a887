"""Rolling a policy out on a batched env and keeping the first episode of every sub-env.

``run_scenario`` builds the env of a scenario (in batches of at most ``batch_envs``
sub-environments, sub-env ``j`` of the scenario and its sensor noise seeded ``seed + j``
whatever the batching), wraps it in the sensor pipeline, and steps it until the first episode of every
sub-environment has ended. An episode ends at

* a fall (``terminated``) or diverged physics (``diverged``),
* the time limit (``truncated``, ``episode_length_s`` of the scenario),
* with ``stop_at_goal`` (the default), on an obstacle course, the first step at which the
  env reports success, i.e. the base has passed the goal line without falling. This
  decides the episode (later steps could only turn a success into a fall on the flat run-out,
  or -- for ``goal: first_block`` -- on the second block, which that test does not measure)
  and saves simulation time.

After its episode ended a sub-env keeps being stepped with the rest of the batch (the
batched env steps all of them), but nothing of it is recorded any more: the env resets it
automatically and what follows is a second episode the harness ignores.

Per step and episode it records ``proprio`` (37), ``base_pos`` (3) and the x of the
foremost fore foot (``fore_foot_x``, from the foot spheres of the LF/RF shanks), so
metrics and plots never need the simulator again.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import torch

from sparsevis.schema import EnvConfig, TransformsConfig

__all__ = ["EpisodeBatch", "rollout", "run_scenario", "fore_foot_geoms", "FORE_FOOT_OFFSET"]

#: Fallback fore-foot x offset from the base (m, nominal pose: hip 0.277 + shank 0.1).
FORE_FOOT_OFFSET = 0.377


@dataclass
class EpisodeBatch:
    """The first episode of each of ``E`` sub-environments, time series nan-padded to ``T``.

    Attributes:
        control_dt: s per step. Step ``k`` is the state at ``t = (k + 1) * control_dt``.
        seeds: env seed of each episode, ``[E]``.
        lengths: control steps each episode lived (its last step included), ``[E]``.
        end_reason: ``"goal"``, ``"fall"``, ``"diverged"``, ``"time_limit"`` or
            ``"max_steps"`` (the harness's own bound; should not happen), ``[E]``.
        success, fell, diverged: ``[E]`` bool.
        proprio ``[E, T, 37]``, base_pos ``[E, T, 3]``, fore_foot_x ``[E, T]``: float32.
        start_pos: base position after the reset, ``[E, 3]``.
        command: ``(vx, vy, psi_ref)`` of the first step, ``[E, 3]``.
        goal_x, start_x: goal line and first obstacle edge (m), ``[E]``.
        terrain_params: the terrain parameters drawn for each episode.
        fall_cause: for a fall, the fall tests its last state failed, space-separated
            (``LocomotionTask.fall_causes``: ``tilt``, ``height``, ``contact:<body>``);
            ``""`` for every other ending, ``[E]``.
    """

    control_dt: float
    seeds: np.ndarray
    lengths: np.ndarray
    end_reason: list[str]
    success: np.ndarray
    fell: np.ndarray
    diverged: np.ndarray
    proprio: np.ndarray
    base_pos: np.ndarray
    fore_foot_x: np.ndarray
    start_pos: np.ndarray
    command: np.ndarray
    goal_x: np.ndarray
    start_x: np.ndarray
    terrain_params: list[dict] = field(default_factory=list)
    terrain_kind: list[str] = field(default_factory=list)
    fall_cause: list[str] = field(default_factory=list)

    @property
    def n_episodes(self) -> int:
        return int(self.lengths.shape[0])

    @property
    def n_steps(self) -> int:
        return int(self.proprio.shape[1])

    @staticmethod
    def concat(batches: Sequence["EpisodeBatch"]) -> "EpisodeBatch":
        if len(batches) == 1:
            return batches[0]
        T = max(b.n_steps for b in batches)

        def pad(a: np.ndarray) -> np.ndarray:
            if a.shape[1] == T:
                return a
            width = [(0, 0), (0, T - a.shape[1])] + [(0, 0)] * (a.ndim - 2)
            return np.pad(a, width, constant_values=np.nan)

        cat = lambda name: np.concatenate([getattr(b, name) for b in batches])  # noqa: E731
        return EpisodeBatch(
            control_dt=batches[0].control_dt,
            seeds=cat("seeds"),
            lengths=cat("lengths"),
            end_reason=sum((b.end_reason for b in batches), []),
            success=cat("success"),
            fell=cat("fell"),
            diverged=cat("diverged"),
            proprio=np.concatenate([pad(b.proprio) for b in batches]),
            base_pos=np.concatenate([pad(b.base_pos) for b in batches]),
            fore_foot_x=np.concatenate([pad(b.fore_foot_x) for b in batches]),
            start_pos=cat("start_pos"),
            command=cat("command"),
            goal_x=cat("goal_x"),
            start_x=cat("start_x"),
            terrain_params=sum((b.terrain_params for b in batches), []),
            terrain_kind=sum((b.terrain_kind for b in batches), []),
            fall_cause=sum((b.fall_cause for b in batches), []),
        )


def fore_foot_geoms(physics) -> np.ndarray | None:
    """Geom ids of the LF and RF foot spheres, or ``None`` if the model has other names."""
    import mujoco

    model = physics.model.ptr
    ids = []
    for leg in ("LF", "RF"):
        body = next(
            (
                b
                for b in range(model.nbody)
                if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or "").endswith(f"{leg}_SHANK")
            ),
            None,
        )
        if body is None:
            return None
        spheres = [
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] == body and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
        ]
        if not spheres:
            return None
        ids += spheres
    return np.asarray(ids, dtype=int)


def rollout(
    tenv,
    base_env,
    policy,
    *,
    max_steps: int,
    control_dt: float,
    stop_at_goal: bool = True,
    recorder=None,
    seeds: Sequence[int] | None = None,
) -> EpisodeBatch:
    """Step ``tenv`` (``base_env`` wrapped in transforms) until every first episode ended.

    ``policy.act(td)`` must write ``"action"``; ``recorder`` (a ``VideoRecorder``) renders
    its sub-env's episode.
    """
    from torchrl.envs.utils import step_mdp

    n = int(base_env.batch_size[0])
    if hasattr(policy, "reset"):
        policy.reset()
    # A network policy acts row by row, so that an episode does not depend on its batch.
    act = getattr(policy, "act_rows", policy.act)
    with torch.no_grad():
        td = tenv.reset()
    kept = _Recording(td, base_env, max_steps)
    video = recorder if recorder is not None and recorder.env_index < n else None
    if video is not None:
        video.start(kept.physics[video.env_index], kept.start[video.env_index])
    for k in range(max_steps):
        with torch.no_grad():
            td = act(td)
            td = tenv.step(td)
        nxt = td.get("next")
        kept.record(k, nxt)
        ended = kept.end_episodes(k, nxt, stop_at_goal)
        if video is not None and kept.active[video.env_index]:
            video.step(k, nxt["base_pos"].numpy()[video.env_index])
        kept.active &= ~ended
        if not kept.active.any():
            break
        td = step_mdp(td)
    if video is not None:
        video.finish()
    return kept.episodes(control_dt, seeds)


class _Recording:
    """What ``rollout`` keeps of its batch's first episodes as it steps: per step the
    proprioception, the base position and the fore feet's x; per episode how it ended."""

    def __init__(self, td, base_env, max_steps: int):
        from sparsevis.envs.terrain import TERRAIN_KINDS

        n = int(base_env.batch_size[0])
        self.tasks = base_env.tasks
        self.physics = [e.physics for e in base_env.composer_envs]
        self.feet = [fore_foot_geoms(p) for p in self.physics]
        self.terrains = [t.terrain for t in self.tasks]
        self.proprio = np.full((n, max_steps, td["proprio"].shape[-1]), np.nan, np.float32)
        self.base_pos = np.full((n, max_steps, 3), np.nan, np.float32)
        self.fore_foot_x = np.full((n, max_steps), np.nan, np.float32)
        self.start = td["base_pos"].numpy().astype(np.float64).copy()
        self.command = td["task", "command"].numpy().astype(np.float64).copy()
        self.goal_x = td["task", "goal_x"].numpy()[:, 0].astype(np.float64).copy()
        self.kinds = [TERRAIN_KINDS[int(i)] for i in td["task", "terrain"].numpy()[:, 0]]
        self.obstacle = np.isfinite(self.goal_x) & np.array([k != "flat" for k in self.kinds])
        self.active = np.ones(n, bool)
        self.lengths = np.zeros(n, np.int64)
        self.success = np.zeros(n, bool)
        self.fell = np.zeros(n, bool)
        self.diverged = np.zeros(n, bool)
        self.reason = ["max_steps"] * n
        self.fall_cause = [""] * n

    def record(self, k: int, nxt) -> None:
        """Step ``k``'s state of the episodes still running."""
        idx = np.flatnonzero(self.active)
        pos = nxt["base_pos"].numpy()
        self.proprio[idx, k] = nxt["proprio"].numpy()[idx]
        self.base_pos[idx, k] = pos[idx]
        for i in idx:
            ids = self.feet[i]
            front = self.physics[i].data.geom_xpos[ids, 0].max() if ids is not None else pos[i, 0] + FORE_FOOT_OFFSET
            self.fore_foot_x[i, k] = front

    def end_episodes(self, k: int, nxt, stop_at_goal: bool) -> np.ndarray:
        """Close the running episodes that end at step ``k`` (done, or past the goal where
        ``stop_at_goal``); returns which ended."""
        done = nxt["done"].numpy()[:, 0]
        term = nxt["terminated"].numpy()[:, 0]
        succ = nxt["success"].numpy()[:, 0]
        div = nxt["diverged"].numpy()[:, 0]
        goal = stop_at_goal & self.obstacle & succ
        ended = self.active & (done | goal)
        self.lengths[self.active] = k + 1
        for i in np.flatnonzero(ended):
            self.success[i] = bool(succ[i]) and not div[i]
            self.diverged[i] = bool(div[i])
            self.fell[i] = bool(term[i]) and not div[i]
            self.reason[i] = (
                "diverged" if div[i] else "fall" if term[i] else "goal" if goal[i] and not done[i] else "time_limit"
            )
            if self.fell[i]:  # the sub-env still holds the fallen state (it resets on the next step)
                self.fall_cause[i] = " ".join(self.tasks[i].fall_causes())
        return ended

    def episodes(self, control_dt: float, seeds: Sequence[int] | None) -> EpisodeBatch:
        n = len(self.lengths)
        T = int(self.lengths.max()) if n else 0
        return EpisodeBatch(
            control_dt=control_dt,
            seeds=np.asarray(seeds if seeds is not None else np.arange(n), dtype=np.int64),
            lengths=self.lengths,
            end_reason=self.reason,
            success=self.success,
            fell=self.fell,
            diverged=self.diverged,
            proprio=self.proprio[:, :T],
            base_pos=self.base_pos[:, :T],
            fore_foot_x=self.fore_foot_x[:, :T],
            start_pos=self.start,
            command=self.command,
            goal_x=self.goal_x,
            start_x=np.array([t.start_x for t in self.terrains], dtype=np.float64),
            terrain_params=[dict(t.params) for t in self.terrains],
            terrain_kind=self.kinds,
            fall_cause=self.fall_cause,
        )


def run_scenario(
    env_cfg: EnvConfig,
    transforms_cfg: TransformsConfig,
    policy,
    *,
    repetitions: int,
    seed: int = 0,
    batch_envs: int = 60,
    stop_at_goal: bool = True,
    video: Mapping[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
) -> tuple[EpisodeBatch, Any]:
    """Simulate ``repetitions`` episodes of one scenario; returns (episodes, video recorder).

    ``env_cfg``/``transforms_cfg``: the scenario's full configs, typed (the plan's, from
    ``scenarios.env_config`` and ``scenarios.transforms_config``); ``env_cfg.num_envs`` is
    replaced per batch.
    Batch ``b`` seeds its env with ``seed + b * batch_envs``, so episode ``j`` always gets env
    seed ``seed + j`` (terrain, command, initial state), and episode ``j``'s sensor noise and
    random ablation come from its own generator seeded ``seed + j``: any ``batch_envs`` gives
    the same episodes.
    ``video``: kwargs of ``VideoRecorder`` to film episode 0, or ``None``.
    """
    from torchrl.envs import TransformedEnv

    from sparsevis.envs import make_env
    from sparsevis.evaluation.video import VideoRecorder
    from sparsevis.transforms import sensor_pipeline

    # batch_envs >= 1: its rule in the evaluate schema (run.py passes the plan's)
    control_dt = env_cfg.control_dt
    max_steps = int(math.ceil(env_cfg.episode_length_s / control_dt)) + 2
    batches, recorder = [], None
    for b, first in enumerate(range(0, repetitions, batch_envs)):
        n = min(batch_envs, repetitions - first)
        env = make_env(dataclasses.replace(env_cfg, num_envs=n), seed=seed + first)
        streams = [torch.Generator().manual_seed(seed + first + i) for i in range(n)]
        tenv = TransformedEnv(env, sensor_pipeline(transforms_cfg, generator=streams))
        rec = VideoRecorder(**video) if (video is not None and b == 0) else None
        try:
            batches.append(
                rollout(
                    tenv,
                    env,
                    policy,
                    max_steps=max_steps,
                    control_dt=control_dt,
                    stop_at_goal=stop_at_goal,
                    recorder=rec,
                    seeds=range(seed + first, seed + first + n),
                )
            )
        finally:
            tenv.close()
        if rec is not None:
            recorder = rec
        if progress is not None:
            progress(f"{first + n}/{repetitions} episodes")
    return EpisodeBatch.concat(batches), recorder
