"""Terrain difficulty levels, off by default (not the paper's): each robot holds a level per
obstacle kind, moved after each episode by legged_gym's rule or a progress rule, with
optional revisits of lower levels. The rules, the level slices, where the levels live and
the config: docs/env.md, *Terrain levels*."""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping, NamedTuple, Sequence

import numpy as np

from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.schema.env import (
    LEGGED_GYM_PROMOTE_FRACTION,
    TERRAIN_LEVELS_SCHEMAS,
    LeggedGymLevelsConfig,
    ProgressLevelsConfig,
    StartLevels,
    level_range,
    terrain_at_level,
)
from sparsevis.schema.rules import ConfigError, Rule, check_rules, retyped
from sparsevis.schema.terrain import TerrainConfig

__all__ = [
    "TerrainLevels",
    "LevelsConfig",
    "levels_config",
    "EpisodeEnd",
    "level_range",
    "next_level",
    "next_level_legged_gym",
    "initial_level_legged_gym",
    "RULES",
    "RULE_KEYS",
    "levels_checkpoint",
    "levels_from_checkpoint",
    "levels_slice",
]

#: The keys each rule takes (all required but ``rule``, ``revisit_fraction`` and legged_gym's
#: ``max_init_level`` and ``promote_fraction``).
RULE_KEYS = {
    "progress": ("n_levels", "start_level", "promote_distance", "params", "revisit_fraction"),
    "legged_gym": ("n_levels", "params", "max_init_level", "promote_fraction", "revisit_fraction"),
}
RULES = tuple(RULE_KEYS)
LEVEL_KEYS = RULE_KEYS["progress"]  # the keys of the default rule (kept for older imports)

#: ``env.terrain_levels`` as typed data: the schema its ``rule`` picks.
LevelsConfig = ProgressLevelsConfig | LeggedGymLevelsConfig
_WHERE = "env.terrain_levels"


def levels_config(cfg: Mapping | LevelsConfig) -> LevelsConfig:
    """``env.terrain_levels`` as the dataclass of its ``rule`` (``TERRAIN_LEVELS_SCHEMAS``;
    ``progress`` where it is left out), checked once: a mapping is merged over that schema
    (unknown and missing keys, types, rules and relations refused naming the key), an
    instance of one is returned as it is. An env config holds the mapping (its field is a
    tagged union, ``Any``); a caller that builds many robots' levels types it once here.

    Args:
        cfg: ``env.terrain_levels`` as a mapping, or a ``ProgressLevelsConfig`` or
            ``LeggedGymLevelsConfig``.
    """
    if isinstance(cfg, tuple(TERRAIN_LEVELS_SCHEMAS.values())):
        return cfg
    if not isinstance(cfg, Mapping):
        raise ConfigError(f"{_WHERE}={cfg!r} must be a mapping (its keys: those of its rule)")
    rule = cfg.get("rule", "progress")
    if rule not in TERRAIN_LEVELS_SCHEMAS:
        raise ConfigError(f"{_WHERE}.rule={rule!r} must be {Rule(choices=tuple(TERRAIN_LEVELS_SCHEMAS)).describe()}")
    return retyped(TERRAIN_LEVELS_SCHEMAS[rule], cfg, _WHERE)


class EpisodeEnd(NamedTuple):
    """What the rules read of an episode that just ended (SI units, world frame)."""

    fell: bool  # ended in a fall (discount 0)
    progress: float  # m: final base x minus the x of the first obstacle edge
    distance: float  # m: planar distance of the final base position from the spawn point
    command_speed: float  # m/s: |(vx, vy)| of the episode's command
    course_length: float  # m: x of the course's end (the spawn is at x = 0)


def next_level(level: int, n_levels: int, *, fell: bool, progress: float, promote_distance: float) -> int:
    """Rule ``progress``: the level after an episode: one down after a fall, one up after
    walking at least ``promote_distance`` (m) past the first obstacle edge, else unchanged;
    within ``[0, n_levels - 1]``."""
    if fell:
        return max(level - 1, 0)
    if progress >= promote_distance:
        return min(level + 1, n_levels - 1)
    return level


def next_level_legged_gym(
    level: int,
    n_levels: int,
    *,
    distance: float,
    command_speed: float,
    episode_length_s: float,
    course_length: float,
    rng: np.random.Generator,
    promote_fraction: float = LEGGED_GYM_PROMOTE_FRACTION,
) -> int:
    """Rule ``legged_gym`` (``_update_terrain_curriculum``): one up when ``distance`` (m, from
    the spawn point) exceeds ``promote_fraction`` (legged_gym: half) of the course length, else
    one down when it is below half the commanded distance ``command_speed * episode_length_s``;
    a robot promoted from the top level gets a level drawn from ``rng`` uniformly in
    ``[0, n_levels - 1]``; never below 0.  Falls count only through the distance they leave
    (as in legged_gym)."""
    move_up = distance > course_length * promote_fraction
    move_down = (not move_up) and distance < command_speed * episode_length_s * 0.5
    level = level + int(move_up) - int(move_down)
    if level >= n_levels:
        return int(rng.integers(n_levels))
    return max(level, 0)


def initial_level_legged_gym(max_init_level: int, rng: np.random.Generator) -> int:
    """legged_gym's start level: uniform in ``[0, max_init_level]`` (its ``randint(0,
    max_init_terrain_level + 1)``)."""
    return int(rng.integers(max_init_level + 1))


class TerrainLevels:
    """One sub-environment's level per terrain kind (the state of the terrain curriculum).

    Args:
        cfg: ``env.terrain_levels``: its rule's dataclass, or a mapping typed here
            (:func:`levels_config`).
        episode_length_s: the time limit (s); rule ``legged_gym`` needs it.
        initial: start levels, one per ``TERRAIN_KINDS`` (a ``levels_vector`` saved earlier;
            entries of kinds without levels are ignored); by default the rule's start levels.
            It and ``episode_length_s`` are held to ``cfg`` by ``schema.env.StartLevels``.
        seed: seeds the draws of rule ``legged_gym`` (start levels, after the top level),
            from a generator of its own, so that levels leave the episodes' draws unchanged.

    ``draw_level(kind)`` is the level of the next ``kind`` episode (the robot's, or a revisit's
    lower one), ``terrain_config(kind, base, level)`` the terrain config to draw it from;
    ``update(kind, end)`` moves the kind's level after an episode (``EpisodeEnd``) that was
    not a revisit.
    Kinds without listed parameters (flat ground) have no level (``level(kind)`` is -1).
    """

    def __init__(
        self,
        cfg: Mapping | LevelsConfig,
        *,
        episode_length_s: float | None = None,
        initial: Sequence[int] | None = None,
        seed: int | None = None,
    ):
        levels = levels_config(cfg)
        self.rule = levels.rule
        self.n_levels = int(levels.n_levels)
        self.params = {
            k: {p: (float(a), float(b)) for p, (a, b) in dict(v).items()} for k, v in dict(levels.params).items()
        }
        self._rng = np.random.default_rng(None if seed is None else [int(seed), 0x1E7E1])
        row = None if initial is None else np.reshape(initial, (1, -1))  # one robot's row
        env = {"terrain_levels": dataclasses.asdict(levels), "episode_length_s": episode_length_s}
        check_rules(StartLevels, {"env": env, "initial_levels": row})
        if isinstance(levels, LeggedGymLevelsConfig):
            self.promote_distance = math.nan
            self.max_init_level = self.n_levels // 2 if levels.max_init_level is None else int(levels.max_init_level)
            self.promote_fraction = float(levels.promote_fraction)
        else:
            self.promote_distance = float(levels.promote_distance)
        self.episode_length_s = episode_length_s
        self.revisit_fraction = float(levels.revisit_fraction)
        self._revisiting: dict[str, bool] = {}  # per kind: its last drawn episode is a revisit
        if row is not None:
            self._levels = {k: int(v) for k, v in zip(TERRAIN_KINDS, row[0].tolist()) if k in self.params}
        elif self.rule == "legged_gym":
            self._levels = {k: initial_level_legged_gym(self.max_init_level, self._rng) for k in self.params}
        else:
            self._levels = {k: int(levels.start_level) for k in self.params}

    def level(self, kind: str) -> int:
        return self._levels.get(kind, -1)

    def levels_vector(self) -> np.ndarray:
        """Every kind's level in ``TERRAIN_KINDS`` order (int64), -1 for kinds without one."""
        return np.array([self._levels.get(k, -1) for k in TERRAIN_KINDS], dtype=np.int64)

    def update(self, kind: str, end: EpisodeEnd) -> int:
        """Move ``kind``'s level after one of its episodes; returns the new level."""
        if kind not in self._levels:
            return -1
        level = self._levels[kind]
        if self._revisiting.pop(kind, False):  # a lower level's episode says nothing of this one
            return level
        if self.rule == "legged_gym":
            level = next_level_legged_gym(
                level,
                self.n_levels,
                distance=end.distance,
                command_speed=end.command_speed,
                episode_length_s=self.episode_length_s,
                course_length=end.course_length,
                rng=self._rng,
                promote_fraction=self.promote_fraction,
            )
        else:
            level = next_level(
                level, self.n_levels, fell=end.fell, progress=end.progress, promote_distance=self.promote_distance
            )
        self._levels[kind] = level
        return level

    def draw_level(self, kind: str) -> int:
        """The level to draw the next ``kind`` episode at: the robot's own, or with probability
        ``revisit_fraction`` one uniform in ``[0, level - 1]`` (a revisit, which ``update`` then
        leaves out); -1 for a kind without levels.  Draws nothing when ``revisit_fraction`` is
        0, so that the rules' own draws are as without revisits."""
        if kind not in self._levels:
            return -1
        level = self._levels[kind]
        revisit = self.revisit_fraction > 0 and level > 0 and self._rng.random() < self.revisit_fraction
        self._revisiting[kind] = revisit
        return int(self._rng.integers(level)) if revisit else level

    def terrain_config(self, kind: str, base: Mapping | TerrainConfig, level: int | None = None) -> Mapping:
        """``base`` (``env.terrain``: a mapping or a ``TerrainConfig``) with ``kind``'s listed
        parameters narrowed to ``level`` (by default the robot's own), as a mapping; ``base``
        itself for a kind without levels."""
        if kind not in self.params:
            return base
        level = self._levels[kind] if level is None else level
        plain = dataclasses.asdict(base) if isinstance(base, TerrainConfig) else base
        return terrain_at_level(plain, kind, self.params[kind], level, self.n_levels)


# -- training's side: every robot's levels in a checkpoint ----------------------------------
def levels_checkpoint(levels) -> dict | None:
    """The ``terrain_levels`` entry of ``last.pt``: the kinds (columns) and one row of
    levels per robot (``[num_envs, len(TERRAIN_KINDS)]``); ``None`` for none."""
    if levels is None:
        return None
    return {"kinds": list(TERRAIN_KINDS), "levels": np.asarray(levels, dtype=np.int64).tolist()}


def levels_from_checkpoint(entry: Mapping | None, num_envs: int) -> np.ndarray | None:
    """Every robot's levels (``[num_envs, len(TERRAIN_KINDS)]``) from a ``last.pt`` entry
    (columns matched by kind name, -1 for a kind it lacks); ``None`` for none."""
    if entry is None:
        return None
    check_rules(StartLevels, {"env": {"num_envs": num_envs}, "checkpoint_levels": entry})
    saved = np.asarray(entry["levels"], dtype=np.int64)
    out = np.full((num_envs, len(TERRAIN_KINDS)), -1, dtype=np.int64)
    for j, kind in enumerate(entry["kinds"]):
        if kind in TERRAIN_KINDS:
            out[:, TERRAIN_KINDS.index(kind)] = saved[:, j]
    return out


def levels_slice(levels, start: int, count: int):
    """Rows ``start .. start + count - 1`` (the robots of one worker), or ``None``."""
    return None if levels is None else np.asarray(levels)[start : start + count]
