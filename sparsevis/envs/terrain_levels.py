"""Terrain difficulty levels: each robot's obstacles grow as it masters them.

Not in the paper, which samples step and riser heights uniformly in 10-20 cm from the first
obstacle stage on.  This is the terrain curriculum of legged_gym (Rudin et al., 2022,
``legged_gym/envs/base/legged_robot.py: _update_terrain_curriculum``): every sub-environment
holds a level per terrain kind; an episode that ends in a fall moves it one level down, one
that walks far enough past the first obstacle edge without falling moves it one level up.
A robot's levels so hover where it succeeds about half the time, the frontier of what it
can do, instead of failing every episode on risers it cannot climb yet.

Level ``l`` of ``n_levels`` draws each listed parameter uniformly from the ``l``-th of
``n_levels`` equal slices of its ``[easiest, hardest]`` range (m, or deg for slopes), so the
top level draws from the hardest slice only.  Parameters not listed keep the terrain
config's own ranges.

The levels live in the sub-environments (in the collector's worker processes) and are not
saved in checkpoints: a resumed run starts again from ``start_level``, as legged_gym's
runs start from their initial level.  Evaluation scenarios turn levels off.

Config (``env.terrain_levels``; ``null``, the default, turns the mechanism off)::

    terrain_levels:
      n_levels: 10
      start_level: 0
      promote_distance: 1.0        # m past the first obstacle edge, without a fall
      params:
        stairs: {riser: [0.02, 0.20]}
        step: {height: [0.02, 0.20]}
"""

from __future__ import annotations

from typing import Mapping

from sparsevis.envs.terrain import TERRAIN_KINDS

__all__ = ["TerrainLevels", "level_range", "next_level", "validate_terrain_levels", "LEVEL_KEYS"]

LEVEL_KEYS = ("n_levels", "start_level", "promote_distance", "params")


def level_range(easiest: float, hardest: float, level: int, n_levels: int) -> list[float]:
    """The ``[low, high]`` slice of ``[easiest, hardest]`` that ``level`` draws from."""
    width = (hardest - easiest) / n_levels
    return [easiest + width * level, easiest + width * (level + 1)]


def next_level(level: int, n_levels: int, *, fell: bool, progress: float,
               promote_distance: float) -> int:
    """The level after an episode: one down after a fall, one up after walking at least
    ``promote_distance`` (m) past the first obstacle edge, else unchanged; within
    ``[0, n_levels - 1]``."""
    if fell:
        return max(level - 1, 0)
    if progress >= promote_distance:
        return min(level + 1, n_levels - 1)
    return level


def validate_terrain_levels(cfg: Mapping | None, terrain_cfg: Mapping) -> None:
    """Raise ``ValueError`` naming the first bad key or value of ``env.terrain_levels``."""
    if cfg is None:
        return
    if not isinstance(cfg, Mapping):
        raise ValueError(f"env.terrain_levels={cfg!r} must be null or a mapping with keys {list(LEVEL_KEYS)}")
    unknown = sorted(set(cfg) - set(LEVEL_KEYS))
    missing = [k for k in LEVEL_KEYS if k not in cfg]
    if unknown or missing:
        raise ValueError(f"env.terrain_levels: unknown keys {unknown}, missing keys {missing}; "
                         f"allowed: {list(LEVEL_KEYS)}")
    n = cfg["n_levels"]
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise ValueError(f"env.terrain_levels.n_levels={n!r} must be an integer >= 1")
    s = cfg["start_level"]
    if not (isinstance(s, int) and not isinstance(s, bool) and 0 <= s < n):
        raise ValueError(f"env.terrain_levels.start_level={s!r} must be an integer in [0, {n - 1}]")
    d = cfg["promote_distance"]
    if not (isinstance(d, (int, float)) and not isinstance(d, bool) and d > 0):
        raise ValueError(f"env.terrain_levels.promote_distance={d!r} must be a number > 0 (m)")
    params = cfg["params"]
    if not isinstance(params, Mapping) or not params:
        raise ValueError(f"env.terrain_levels.params={params!r} must map terrain kinds to "
                         "{parameter: [easiest, hardest]}")
    for kind, ranges in params.items():
        if kind not in TERRAIN_KINDS or kind == "flat":
            raise ValueError(f"env.terrain_levels.params.{kind}: not an obstacle terrain; allowed: "
                             f"{[k for k in TERRAIN_KINDS if k != 'flat']}")
        for name, pair in dict(ranges).items():
            where = f"env.terrain_levels.params.{kind}.{name}"
            own = dict(terrain_cfg.get(kind) or {})
            if name not in own:
                raise ValueError(f"{where}: {kind} has no parameter {name!r}; allowed: {sorted(own)}")
            if not (isinstance(pair, (list, tuple)) and len(pair) == 2
                    and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in pair)
                    and 0 <= pair[0] <= pair[1]):
                raise ValueError(f"{where}={pair!r} must be an [easiest, hardest] pair with "
                                 "0 <= easiest <= hardest")
    # The easiest and the hardest level must both be terrains the generators can build.
    from sparsevis.envs.terrain import validate_terrain_config

    for level in (0, n - 1):
        levels = TerrainLevels({**cfg, "start_level": level})
        for kind in levels.params:
            try:
                validate_terrain_config(levels.terrain_config(kind, terrain_cfg))
            except ValueError as err:
                raise ValueError(f"env.terrain_levels: level {level} of {kind} is not a valid "
                                 f"terrain: {err}") from None


class TerrainLevels:
    """One sub-environment's level per terrain kind (the state of the terrain curriculum).

    ``terrain_config(kind, base)`` is the terrain config to draw the next ``kind`` episode
    from; ``update(kind, fell=..., progress=...)`` moves the kind's level after an episode.
    Kinds without listed parameters (flat ground) have no level (``level(kind)`` is -1).
    """

    def __init__(self, cfg: Mapping):
        self.n_levels = int(cfg["n_levels"])
        self.promote_distance = float(cfg["promote_distance"])
        self.params = {k: {p: (float(a), float(b)) for p, (a, b) in dict(v).items()}
                       for k, v in dict(cfg["params"]).items()}
        self._levels = {k: int(cfg["start_level"]) for k in self.params}

    def level(self, kind: str) -> int:
        return self._levels.get(kind, -1)

    def update(self, kind: str, *, fell: bool, progress: float) -> int:
        """Move ``kind``'s level after one of its episodes; returns the new level."""
        if kind in self._levels:
            self._levels[kind] = next_level(self._levels[kind], self.n_levels, fell=fell,
                                            progress=progress, promote_distance=self.promote_distance)
        return self.level(kind)

    def terrain_config(self, kind: str, base: Mapping) -> Mapping:
        """``base`` (``env.terrain``) with ``kind``'s listed parameters narrowed to its level."""
        if kind not in self.params:
            return base
        level = self._levels[kind]
        own = dict(base.get(kind) or {})
        own.update({p: level_range(a, b, level, self.n_levels) for p, (a, b) in self.params[kind].items()})
        return {**base, kind: own}
