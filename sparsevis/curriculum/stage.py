"""A curriculum stage as data: the task distribution p(T) and the command ranges per terrain.

Sec. II-C-3 of the paper: "the control task T_i for each of the parallel environments is
sampled from a specified probability distribution p(T), which is modified during the
different stages of the training curriculum".  A :class:`Stage` is exactly that
distribution: which terrain kind an episode gets (``terrain_probs``) and how its reference
velocity is drawn on that terrain (``commands``).  Terrain *parameters* (step heights,
ramp angles, ...) are not part of a stage; the environment samples them from its terrain
config.

The numbers live in ``conf/curriculum/stage/*.yaml``; this module only checks them.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from sparsevis.envs.task_spec import interval, real
from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.schema import CommandConfig, check_rules


__all__ = ["CommandRange", "FrozenMapping", "Stage", "TERRAIN_KINDS"]


def whole(value: Any, what: str, minimum: int = 0, allowed: str | None = None) -> int:
    """``value`` as an int >= ``minimum`` (an integral float such as ``1e6`` too, no bool):
    the one count check of stages and of the schedule's frames and saved state."""
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not (math.isfinite(value) and value == int(value) and value >= minimum)
    ):
        words = allowed or f"a {'non-negative' if minimum == 0 else 'positive'} integer"
        raise ValueError(f"{what} must be {words}, got {value!r}")
    return int(value)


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


#: Tolerance on sum(p(T)) == 1.
PROB_SUM_TOL = 1e-6


@dataclass(frozen=True)
class Stage:
    """One stage of the curriculum.

    Args:
        name: the stage's name (``"warmup"``, ``"alpha"``, ...).
        terrain_probs: terrain kind -> probability of an episode on it, p(T).  Every key is
            one of :data:`TERRAIN_KINDS`; values are >= 0 and sum to 1 (within 1e-6).
            Kinds left out have probability 0.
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
            raise ValueError(f"Stage.name must be a non-empty string, got {self.name!r}")
        where = f"stage {self.name!r}"
        allowed = ", ".join(TERRAIN_KINDS)

        if not isinstance(self.terrain_probs, Mapping) or not self.terrain_probs:
            raise ValueError(
                f"{where}: terrain_probs must be a non-empty mapping terrain -> probability, got {self.terrain_probs!r}"
            )
        probs: dict[str, float] = {}
        for kind, p in self.terrain_probs.items():
            if kind not in TERRAIN_KINDS:
                raise ValueError(f"{where}: terrain_probs has unknown terrain {kind!r}; allowed: {allowed}")
            p = real(p, f"{where}: terrain_probs[{kind!r}]")
            if p < 0:
                raise ValueError(f"{where}: terrain_probs[{kind!r}] must be >= 0, got {p!r}")
            probs[kind] = p
        total = math.fsum(probs.values())
        if abs(total - 1.0) > PROB_SUM_TOL:
            raise ValueError(
                f"{where}: terrain_probs must sum to 1, got sum {total!r} for {probs}; "
                "when overriding one probability adjust another one too"
            )

        if not isinstance(self.commands, Mapping):
            raise ValueError(f"{where}: commands must be a mapping terrain -> CommandRange, got {self.commands!r}")
        commands: dict[str, CommandRange] = {}
        for kind, rng in self.commands.items():
            if kind not in TERRAIN_KINDS:
                raise ValueError(f"{where}: commands has unknown terrain {kind!r}; allowed: {allowed}")
            if isinstance(rng, Mapping):
                unknown = sorted(set(rng) - {"vx", "vy", "zero_below"})
                if unknown:
                    raise ValueError(
                        f"{where}: commands[{kind!r}] has unknown keys {unknown}; allowed: vx, vy, zero_below"
                    )
                try:
                    rng = CommandRange(**rng)
                except ValueError as err:
                    raise ValueError(f"{where}: commands[{kind!r}]: {err}") from None
            elif not isinstance(rng, CommandRange):
                raise ValueError(
                    f"{where}: commands[{kind!r}] must be a CommandRange or a mapping with "
                    f"vx, vy, zero_below, got {rng!r}"
                )
            commands[kind] = rng
        missing = [k for k, p in probs.items() if p > 0 and k not in commands]
        if missing:
            raise ValueError(
                f"{where}: no command range for terrain(s) {missing} that have a positive "
                f"probability; commands has {sorted(commands)}"
            )

        max_frames = self.max_frames
        if max_frames is not None:
            max_frames = whole(max_frames, f"{where}: max_frames", minimum=1, allowed="a positive integer or None")
        if not isinstance(self.end_on_noise, bool):
            raise ValueError(f"{where}: end_on_noise must be a bool, got {self.end_on_noise!r}")
        if not self.end_on_noise and max_frames is None:
            raise ValueError(f"{where}: end_on_noise=False needs max_frames, otherwise the stage never ends")

        order = {k: i for i, k in enumerate(TERRAIN_KINDS)}
        object.__setattr__(self, "terrain_probs", FrozenMapping(sorted(probs.items(), key=lambda kv: order[kv[0]])))
        object.__setattr__(self, "commands", FrozenMapping(sorted(commands.items(), key=lambda kv: order[kv[0]])))
        object.__setattr__(self, "max_frames", max_frames)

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
