"""A curriculum stage as data: the task distribution p(T) and the command ranges per terrain.

Sec. II-C-3 of the paper: "the control task T_i for each of the parallel environments is
sampled from a specified probability distribution p(T), which is modified during the
different stages of the training curriculum".  A :class:`Stage` is exactly that
distribution: which terrain kind an episode gets (``terrain_probs``) and how its reference
velocity is drawn on that terrain (``commands``).  Terrain *parameters* (step heights,
ramp angles, ...) are not part of a stage; the environment samples them from its terrain
config.

The numbers live in ``conf/curriculum/stage/*.yaml``; their rules in ``sparsevis.schema.curriculum``
(``StageConfig``), which this module holds its arguments to.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass
from typing import Any

from sparsevis.envs.task_spec import interval, real
from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.schema import CommandConfig, StageConfig, check_rules


__all__ = ["CommandRange", "FrozenMapping", "Stage", "TERRAIN_KINDS"]


class FrozenMapping(Mapping):
    """A read-only, hashable and picklable mapping (``MappingProxyType`` cannot be pickled).

    Keeps the insertion order of ``items``.  Two ``FrozenMapping`` compare equal to each
    other and to plain dicts with the same items, whatever the order.
    """

    __slots__ = ("_data",)

    def __init__(self, items: Mapping | Iterable[tuple[Any, Any]] = ()):
        object.__setattr__(self, "_data", dict(items))

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self) -> Iterator:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        return hash(frozenset(self._data.items()))

    def __setattr__(self, name, value):
        raise AttributeError("FrozenMapping is read-only")

    def __reduce__(self):
        return (FrozenMapping, (tuple(self._data.items()),))

    def __repr__(self) -> str:
        return f"FrozenMapping({self._data!r})"


@dataclass(frozen=True)
class CommandRange:
    """How one terrain kind's reference velocity is drawn (body/heading frame, m/s).

    ``vx`` and ``vy`` are drawn independently and uniformly from their ``(lo, hi)`` ranges
    (``lo == hi`` gives that constant, e.g. ``vy=(0, 0)``).  After drawing, a forward
    velocity with ``|vx| < zero_below`` is set to exactly 0: the warm-up's "uniform
    [0, 0.7] m/s, where all values below 0.15 m/s are clipped to zero", which gives the
    policy standing-still tasks with probability 0.15 / 0.7.  The rule applies to ``vx``
    only, never to ``vy`` nor to the planar speed ||(vx, vy)||: the paper states the
    clipping for the forward component and says that later stages sample flat-floor tasks
    "as in the warm-up" before adding the lateral component, so from stage beta on a
    flat task may be purely lateral (vx = 0, vy != 0).  Obstacle tasks use vx in
    [0.15, 0.7] and need no clipping (``zero_below=0``).

    The reference yaw is always 0 during training (Sec. II-C-3), so it has no range here.
    """

    vx: tuple[float, float] = (0.0, 0.0)
    vy: tuple[float, float] = (0.0, 0.0)
    zero_below: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "vx", interval(self.vx, "CommandRange.vx"))
        object.__setattr__(self, "vy", interval(self.vy, "CommandRange.vy"))
        zero_below = real(self.zero_below, "CommandRange.zero_below")
        check_rules(CommandConfig, {"zero_below": zero_below}, "CommandRange")  # >= 0: the schema field's rule
        object.__setattr__(self, "zero_below", zero_below)


@dataclass(frozen=True)
class Stage:
    """One stage of the curriculum.

    Args:
        name: the stage's name (``"warmup"``, ``"alpha"``, ...).
        terrain_probs: terrain kind -> probability of an episode on it, p(T).  Every key is
            one of :data:`TERRAIN_KINDS`; values are >= 0 and sum to 1 (within 1e-6, the
            schema's ``PROB_SUM_TOL``).  Kinds left out have probability 0.
        commands: terrain kind -> :class:`CommandRange` (or a mapping with its fields).
            Every kind with a positive probability needs an entry; entries for kinds of
            probability 0 are allowed (and unused).
        max_frames: if set, the stage ends after this many environment frames (control
            steps summed over all sub-environments) even if the noise criterion is not met.
        end_on_noise: whether the stage ends when the policy noise reaches the curriculum's
            minimum (the paper's criterion; ``False`` for the uniform baseline, which runs
            for ``max_frames``).  A stage must have at least one way to end.

    Both mappings are stored read-only in the canonical order of :data:`TERRAIN_KINDS`,
    so two stages with the same numbers are equal and sample identically whatever the
    order their config listed the kinds in.
    """

    name: str
    terrain_probs: Mapping[str, float]
    commands: Mapping[str, CommandRange]
    max_frames: int | None = None
    end_on_noise: bool = True

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"Stage.name={self.name!r} must be a non-empty string (a stage config's name or its key)")
        where = f"stages.{self.name}"
        # The arguments as they are (a CommandRange as its fields: the schema's mapping of one)
        # to the stage config's rules and relations; converted below, once they all hold.
        commands = self.commands
        if isinstance(commands, Mapping):
            commands = {k: asdict(r) if isinstance(r, CommandRange) else r for k, r in commands.items()}
        args = dict(
            terrain_probs=self.terrain_probs,
            commands=commands,
            max_frames=self.max_frames,
            end_on_noise=self.end_on_noise,
        )
        check_rules(StageConfig, args, where)
        ranges = {}
        for kind, rng in commands.items():
            try:
                ranges[kind] = CommandRange(**rng)
            except ValueError as err:
                raise ValueError(f"{where}.commands.{kind}: {err}") from None

        order = {k: i for i, k in enumerate(TERRAIN_KINDS)}
        probs = {k: float(p) for k, p in self.terrain_probs.items()}
        object.__setattr__(self, "terrain_probs", FrozenMapping(sorted(probs.items(), key=lambda kv: order[kv[0]])))
        object.__setattr__(self, "commands", FrozenMapping(sorted(ranges.items(), key=lambda kv: order[kv[0]])))
        object.__setattr__(self, "max_frames", None if self.max_frames is None else int(self.max_frames))

    @property
    def terrains(self) -> tuple[str, ...]:
        """The terrain kinds with a positive probability, in canonical order."""
        return tuple(k for k, p in self.terrain_probs.items() if p > 0)

    def command_range(self, terrain: str) -> CommandRange:
        """The command range of ``terrain`` (ValueError if this stage has none)."""
        try:
            return self.commands[terrain]
        except KeyError:
            raise ValueError(
                f"stage {self.name!r} has no command range for terrain {terrain!r}; it has {list(self.commands)}"
            ) from None
