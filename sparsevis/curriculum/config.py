"""Hydra/OmegaConf configs -> :class:`Stage` and :class:`Curriculum`.

Layout (``conf/``)::

    curriculum/stage/<name>.yaml       one stage: name, terrain_probs, commands, max_frames, end_on_noise
    curriculum/paper.yaml     warmup, alpha, beta, gamma, delta composed under ``stages.<name>``
    curriculum/uniform.yaml   the single ``uniform`` stage (the paper's Fig. 5 baseline)

A curriculum node has the keys ``order`` (stage names in training order), ``stages``
(name -> stage node), ``min_policy_noise`` (all three required), and optionally ``noise_tol``, ``start`` and
``stop_after``.  Unknown keys raise, naming them, so a typo on the command line is not
silently ignored.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .schedule import NOISE_TOL, Curriculum
from .stage import CommandRange, Stage

__all__ = ["curriculum_from_config", "stage_from_config"]

STAGE_KEYS = ("name", "terrain_probs", "commands", "max_frames", "end_on_noise")
COMMAND_KEYS = ("vx", "vy", "zero_below")
CURRICULUM_KEYS = ("order", "stages", "min_policy_noise", "noise_tol", "start", "stop_after")


def _plain(cfg: Any) -> Any:
    """A DictConfig/ListConfig as plain containers (interpolations resolved)."""
    try:
        from omegaconf import Container, OmegaConf
    except ImportError:  # pragma: no cover - hydra-core is a dependency
        return cfg
    if isinstance(cfg, Container):
        return OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    return cfg


def _check_keys(node: Mapping, allowed: tuple[str, ...], what: str) -> None:
    unknown = sorted(str(k) for k in set(node) - set(allowed))
    if unknown:
        raise ValueError(f"{what} has unknown keys {unknown}; allowed: {', '.join(allowed)}")


def stage_from_config(cfg: Any, name: str | None = None) -> Stage:
    """Build a :class:`Stage` from a stage node (``conf/curriculum/stage/*.yaml``) or a plain mapping.

    ``name`` is the stage's key when it comes from a curriculum's ``stages``; a ``name`` in
    the node must then agree with it.  Without ``name`` the node must have one.
    """
    node = _plain(cfg)
    if not isinstance(node, Mapping):
        raise ValueError(f"a stage config must be a mapping, got {node!r}")
    what = f"stage config {name or node.get('name')!r}"
    _check_keys(node, STAGE_KEYS, what)
    cfg_name = node.get("name")
    if name is not None and cfg_name is not None and cfg_name != name:
        raise ValueError(
            f"stage config under key {name!r} has name {cfg_name!r}; make them agree "
            f"(e.g. override stages.{name}.name={name})"
        )
    stage_name = name if name is not None else cfg_name
    if stage_name is None:
        raise ValueError("a stage config needs a name (key 'name'), got none")

    for key in ("terrain_probs", "commands"):
        if key not in node or node[key] is None:
            raise ValueError(f"{what} needs key {key!r}")
    commands = node["commands"]
    if not isinstance(commands, Mapping):
        raise ValueError(f"{what}: commands must be a mapping terrain -> range, got {commands!r}")
    ranges = {}
    for kind, rng in commands.items():
        if not isinstance(rng, Mapping):
            raise ValueError(
                f"{what}: commands[{kind!r}] must be a mapping with {', '.join(COMMAND_KEYS)}, "
                f"got {rng!r}"
            )
        _check_keys(rng, COMMAND_KEYS, f"{what}: commands[{kind!r}]")
        try:
            ranges[kind] = CommandRange(**rng)
        except ValueError as err:
            raise ValueError(f"{what}: commands[{kind!r}]: {err}") from None
    return Stage(
        name=stage_name,
        terrain_probs=node["terrain_probs"],
        commands=ranges,
        max_frames=node.get("max_frames"),
        end_on_noise=node.get("end_on_noise", True),
    )


def curriculum_from_config(cfg: Any) -> Curriculum:
    """Build a :class:`Curriculum` from a curriculum node (``conf/curriculum/*.yaml``).

    Every name in ``order`` must be a key of ``stages``; stages left out of ``order`` are
    still checked but not trained (so ``curriculum.order=[warmup,alpha]`` drops the rest).
    """
    node = _plain(cfg)
    if not isinstance(node, Mapping):
        raise ValueError(f"a curriculum config must be a mapping, got {node!r}")
    _check_keys(node, CURRICULUM_KEYS, "curriculum config")
    for key in ("order", "stages", "min_policy_noise"):
        if key not in node or node[key] is None:
            raise ValueError(f"curriculum config needs key {key!r}")
    stages_node = node["stages"]
    if not isinstance(stages_node, Mapping):
        raise ValueError(f"curriculum config: stages must be a mapping, got {stages_node!r}")
    order = node["order"]
    if isinstance(order, str) or not isinstance(order, (list, tuple)) or not order:
        raise ValueError(f"curriculum config: order must be a non-empty list of names, got {order!r}")
    missing = [n for n in order if n not in stages_node]
    if missing:
        raise ValueError(
            f"curriculum config: order names stage(s) {missing} that are not in stages "
            f"{list(stages_node)}"
        )
    built = {key: stage_from_config(sub, name=key) for key, sub in stages_node.items()}
    return Curriculum(
        [built[n] for n in order],
        min_policy_noise=node["min_policy_noise"],
        noise_tol=node.get("noise_tol", NOISE_TOL),
        start=node.get("start"),
        stop_after=node.get("stop_after"),
    )
