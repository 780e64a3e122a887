"""Hydra/OmegaConf configs -> :class:`Stage` and :class:`Curriculum`.

Layout (``conf/``)::

    curriculum/stage/<name>.yaml       one stage: name, terrain_probs, commands, max_frames, end_on_noise
    curriculum/paper.yaml     warmup, alpha, beta, gamma, delta composed under ``stages.<name>``
    curriculum/uniform.yaml   the single ``uniform`` stage (the paper's Fig. 5 baseline)

A curriculum node has the keys ``order`` (stage names in training order), ``stages``
(name -> stage node), ``min_policy_noise`` (all three required), and optionally ``noise_tol``, ``start`` and
``stop_after``: its schema is ``sparsevis.schema.CurriculumConfig``, so unknown keys, missing
keys and wrong types raise naming the key and the value (a typo on the command line is not
silently ignored).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sparsevis.schema import CommandConfig, CurriculumConfig, StageConfig, as_plain, checked

from .schedule import Curriculum
from .stage import Stage

__all__ = ["curriculum_from_config", "stage_from_config"]


def stage_from_config(cfg: Any, name: str | None = None) -> Stage:
    """Build a :class:`Stage` from a stage node (``conf/curriculum/stage/*.yaml``) or a plain mapping.

    Keys and types: the schema (``sparsevis.schema.StageConfig``, ``CommandConfig`` per
    terrain). ``name`` is the stage's key when it comes from a curriculum's ``stages``; a
    ``name`` in the node must then agree with it. Without ``name`` the node must have one
    (``Stage`` refuses none).
    """
    node = as_plain(cfg, throw_on_missing=True)
    if not isinstance(node, Mapping):
        raise ValueError(f"a stage config must be a mapping, got {node!r}")
    where = f"stages.{name or node.get('name')}"
    node = checked(StageConfig, node, where)
    cfg_name = node["name"]
    if name is not None and cfg_name is not None and cfg_name != name:
        raise ValueError(
            f"stage config under key {name!r} has name {cfg_name!r}; make them agree "
            f"(e.g. override stages.{name}.name={name})"
        )
    # commands: each entry against CommandConfig (missing vx, vy); Stage holds the rest, a
    # missing name included, to the same schema
    commands = {kind: checked(CommandConfig, rng, f"{where}.commands.{kind}") for kind, rng in node["commands"].items()}
    return Stage(
        name=name if name is not None else cfg_name,
        terrain_probs=node["terrain_probs"],
        commands=commands,
        max_frames=node["max_frames"],
        end_on_noise=node["end_on_noise"],
    )


def curriculum_from_config(cfg: Any) -> Curriculum:
    """Build a :class:`Curriculum` from a curriculum node (``conf/curriculum/*.yaml``).

    Keys, types and what ``order`` may name: the schema (``sparsevis.schema.CurriculumConfig``):
    every name in ``order`` must be a key of ``stages``; stages left out of ``order`` are still checked but
    not trained (so ``curriculum.order=[warmup,alpha]`` drops the rest).
    """
    node = as_plain(cfg, throw_on_missing=True)
    if not isinstance(node, Mapping):
        raise ValueError(f"a curriculum config must be a mapping, got {node!r}")
    node = checked(CurriculumConfig, node, "curriculum")  # order: names of stages, the schema's rule
    order, stages_node = node["order"], node["stages"]
    built = {key: stage_from_config(sub, name=key) for key, sub in stages_node.items()}
    return Curriculum(
        [built[n] for n in order],
        min_policy_noise=node["min_policy_noise"],
        noise_tol=node["noise_tol"],
        start=node["start"],
        stop_after=node["stop_after"],
    )
