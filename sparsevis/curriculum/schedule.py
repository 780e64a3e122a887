"""Stage advancement: when a curriculum stage ends and which stage comes next.

Sec. II-C-3: "During each training stage, the first policy to achieve a minimum policy noise
of 0.2 is selected, where noise is calculated as the standard deviation of action outputs
from the mean output during that stage."  The policy noise is the std of the policy's action
distribution averaged over the action dimensions.  raisimGymTorch (the paper's stack) clamps
that std from below at the same 0.2 (Table I, "Minimum policy noise: 0.2"), so the noise can
only *reach* the floor, never pass it: reaching it is the signal, and the comparison is
``noise <= min_policy_noise + noise_tol`` with a tolerance :data:`NOISE_TOL` for float32
round-off (a mean of float32 0.2's is 0.2 + ~3e-9, not 0.2).

Typical use in a training loop::

    cur = curriculum_from_config(cfg.curriculum)
    env.set_task_sampler(cur.current_sampler())
    for batch in collector:
        ...ppo update...
        if cur.observe(policy_noise=float(std.mean()), frames=batch.numel()):
            save_policy(cur.current_stage.name)      # the selected policy of this stage
            if not cur.advance():
                break                                # curriculum finished
            env.set_task_sampler(cur.current_sampler())
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

from sparsevis.envs.task_spec import real
from sparsevis.schema import CurriculumConfig, check_rules, checked
from sparsevis.schema.curriculum import STATE_VERSION, CurriculumStateConfig, StageRecordConfig

from .sampler import StageSampler
from .stage import Stage

__all__ = ["Curriculum", "NOISE_TOL", "StageRecord"]

#: Absolute tolerance on reaching the minimum policy noise (float32 round-off of a mean of
#: clamped stds is ~1e-7 at worst; 1e-5 is far below any meaningful change of the noise).
NOISE_TOL = 1e-5


@dataclass(frozen=True)
class StageRecord:
    """How a stage ended.

    ``frames``: frames trained in the stage; ``total_frames``: frames since the curriculum
    started (the uniform baseline's budget is the curriculum's final ``total_frames``);
    ``noise``: the last observed policy noise (None if none was observed);
    ``reason``: ``"noise"``, ``"max_frames"`` or ``"manual"`` (``advance()`` before the end).
    """

    stage: str
    frames: int
    total_frames: int
    noise: float | None
    reason: str


class Curriculum:
    """An ordered list of stages, the current one, and the rule that ends a stage.

    Args:
        stages: the stages in training order (names must be unique).
        min_policy_noise: the policy noise that ends a stage (0.2 in the paper).
        noise_tol: tolerance on reaching ``min_policy_noise`` (see module docs).
        start: name of the stage to start at (default: the first).
        stop_after: name of the last stage to train (default: the last one); with
            ``start == stop_after`` a single stage is trained alone.
    """

    def __init__(
        self,
        stages: Sequence[Stage],
        min_policy_noise: float = 0.2,
        *,
        noise_tol: float = NOISE_TOL,
        start: str | None = None,
        stop_after: str | None = None,
    ):
        stages = tuple(stages)
        for s in stages:
            if not isinstance(s, Stage):
                raise ValueError(f"curriculum stages must be Stage objects, got {s!r}")
        # finite numbers, then CurriculumConfig's rules (> 0, >= 0) and relations of its order
        # (the stages' names: at least one, each once)
        min_policy_noise, noise_tol = real(min_policy_noise, "min_policy_noise"), real(noise_tol, "noise_tol")
        args = {"order": [s.name for s in stages], "min_policy_noise": min_policy_noise, "noise_tol": noise_tol}
        check_rules(CurriculumConfig, args, "curriculum")

        self._stages = stages
        self.min_policy_noise = float(min_policy_noise)
        self.noise_tol = float(noise_tol)
        self._samplers: dict[int, StageSampler] = {}
        self._history: list[StageRecord] = []
        self._total_frames = 0
        self._stop = len(stages) - 1
        self._reset_stage(0)
        if stop_after is not None:
            self._stop = self._index_of(stop_after)
        if start is not None:
            self.start_at(start)

    # ------------------------------------------------------------------ read-only views
    @property
    def stages(self) -> tuple[Stage, ...]:
        return self._stages

    @property
    def stage_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self._stages)

    @property
    def index(self) -> int:
        """Index of the current stage in :attr:`stages`."""
        return self._index

    @property
    def finished(self) -> bool:
        """True once ``advance()`` was called after the last stage to train."""
        return self._finished

    @property
    def stage_ended(self) -> bool:
        """True when the current stage has ended and ``advance()`` has not been called yet."""
        return self._stage_ended

    @property
    def current_stage(self) -> Stage:
        if self._finished:
            raise RuntimeError("the curriculum is finished: there is no current stage")
        return self._stages[self._index]

    @property
    def frames_in_stage(self) -> int:
        return self._frames_in_stage

    @property
    def total_frames(self) -> int:
        return self._total_frames

    @property
    def history(self) -> tuple[StageRecord, ...]:
        """One record per stage that ended, in order."""
        return tuple(self._history)

    def current_sampler(self) -> StageSampler:
        """The task sampler of the current stage (one cached object per stage)."""
        stage = self.current_stage
        if self._index not in self._samplers:
            self._samplers[self._index] = StageSampler(stage)
        return self._samplers[self._index]

    def __len__(self) -> int:
        return len(self._stages)

    def __repr__(self) -> str:
        where = "finished" if self._finished else f"stage={self.current_stage.name!r}"
        return f"Curriculum({list(self.stage_names)}, {where}, frames_in_stage={self._frames_in_stage})"

    # ------------------------------------------------------------------ transitions
    def _index_of(self, name: str) -> int:
        names = self.stage_names
        if name not in names:
            raise ValueError(f"unknown stage {name!r}; stages are: {', '.join(names)}")
        return names.index(name)

    def _reset_stage(self, index: int) -> None:
        self._index = index
        self._frames_in_stage = 0
        self._last_noise: float | None = None
        self._stage_ended = False
        self._finished = False

    def start_at(self, name: str, *, alone: bool = False) -> None:
        """Make ``name`` the current stage, with no frames trained in it yet.

        With ``alone=True`` the curriculum finishes after this stage (``stage=alpha`` run
        from a warm-up policy); otherwise it goes on to the following stages up to
        ``stop_after``.  The history is kept.
        """
        index = self._index_of(name)
        if alone:
            self._stop = index
        elif index > self._stop:
            raise ValueError(
                f"cannot start at stage {name!r}: it comes after stop_after={self.stage_names[self._stop]!r}"
            )
        self._reset_stage(index)

    def observe(self, policy_noise: float, frames: int) -> bool:
        """Report a policy update; True when it ends the current stage.

        Args:
            policy_noise: the updated policy's noise, the std of its action distribution
                averaged over the action dimensions.
            frames: environment frames collected for this update (added to the stage's
                count; not a running total).

        The stage ends when the stage ends on noise and ``policy_noise <= min_policy_noise
        + noise_tol`` (that policy is the stage's selected one), or when the stage has a
        ``max_frames`` and its frame count reached it.  Once a stage has ended, call
        :meth:`advance` before observing again.
        """
        if self._finished:
            raise RuntimeError("the curriculum is finished; observe() has nothing to observe")
        if self._stage_ended:
            raise RuntimeError(f"stage {self.current_stage.name!r} has already ended; call advance() first")
        noise = real(policy_noise, "policy_noise")
        if noise < 0:
            raise ValueError(f"policy_noise must be a finite number >= 0, got {policy_noise!r}")
        check_rules(StageRecordConfig, {"frames": frames}, "observe")  # a count >= 0, as a record's
        frames = int(frames)

        stage = self.current_stage
        self._frames_in_stage += frames
        self._total_frames += frames
        self._last_noise = noise
        reason = None
        if stage.end_on_noise and noise <= self.min_policy_noise + self.noise_tol:
            reason = "noise"
        elif stage.max_frames is not None and self._frames_in_stage >= stage.max_frames:
            reason = "max_frames"
        if reason is None:
            return False
        self._end_stage(reason)
        return True

    def _end_stage(self, reason: str) -> None:
        self._history.append(
            StageRecord(
                stage=self.current_stage.name,
                frames=self._frames_in_stage,
                total_frames=self._total_frames,
                noise=self._last_noise,
                reason=reason,
            )
        )
        self._stage_ended = True

    def advance(self) -> bool:
        """Move to the next stage; False (and :attr:`finished`) after the last one.

        Called before the current stage ended, it ends it by hand (recorded as
        ``"manual"``).
        """
        if self._finished:
            return False
        if not self._stage_ended:
            self._end_stage("manual")
        if self._index >= self._stop:
            self._finished = True
            self._stage_ended = False
            return False
        self._reset_stage(self._index + 1)
        return True

    # ------------------------------------------------------------------ checkpointing
    def state_dict(self) -> dict:
        """The curriculum's progress as plain Python types (safe for ``json``/``torch.save``).

        The stages themselves are config, not state: they are not stored, only their names
        (checked on load).
        """
        return {
            "version": STATE_VERSION,
            "stage_names": list(self.stage_names),
            "stage": self.stage_names[self._index],
            "index": self._index,
            "stop_after": self.stage_names[self._stop],
            "frames_in_stage": self._frames_in_stage,
            "total_frames": self._total_frames,
            "last_noise": self._last_noise,
            "stage_ended": self._stage_ended,
            "finished": self._finished,
            "history": [asdict(r) for r in self._history],
        }

    def load_state_dict(self, state: Mapping) -> None:
        """Restore the progress saved by :meth:`state_dict` (same stage names required)."""
        if not isinstance(state, Mapping):
            raise ValueError(f"a curriculum state must be a mapping, got {type(state).__name__}")
        # keys, version, counts and the index's stage: the schema (the values as saved, a count
        # may be an integral float); that its stages are this curriculum's needs more
        state = checked(CurriculumStateConfig, state, "state")
        if list(state["stage_names"]) != list(self.stage_names):
            raise ValueError(
                f"curriculum state is for stages {list(state['stage_names'])}, this curriculum "
                f"has {list(self.stage_names)}"
            )
        index, stop = int(state["index"]), self._index_of(state["stop_after"])
        for i, rec in enumerate(state["history"]):  # the walker does not walk lists
            check_rules(StageRecordConfig, rec, f"state.history[{i}]")
        last_noise = state["last_noise"]
        history = [StageRecord(**rec) for rec in state["history"]]

        self._index = index
        self._stop = stop
        self._frames_in_stage = int(state["frames_in_stage"])
        self._total_frames = int(state["total_frames"])
        self._last_noise = None if last_noise is None else float(last_noise)
        self._stage_ended = bool(state["stage_ended"])
        self._finished = bool(state["finished"])
        self._history = history
