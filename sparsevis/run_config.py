"""What a training command line may say: resume rules and settings training never reads.

A resumed run continues with its own ``config.yaml``; the command line may change only
:data:`RESUME_SETTINGS` (budget, checkpointing, progress, device, collector, logger). Any other key
whose value differs from the saved one is refused by name (:func:`resume_conflicts`) rather
than silently ignored. ``env.task`` is refused in training at all (:func:`ignored_in_training`):
the curriculum draws every episode's terrain and command.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Iterable, Mapping, Sequence

from sparsevis.schema import EnvConfig

__all__ = [
    "RESUME_SETTINGS",
    "ResumeConflict",
    "describe_conflicts",
    "ignored_in_training",
    "override_keys",
    "resume_conflicts",
]

#: What a resumed run takes from the new command line; everything else is the run's own config.
RESUME_SETTINGS = (
    "resume",
    "total_frames",
    "max_hours",
    "checkpoint_every",
    "snapshot_every",
    "progress",
    "device",
    "collector",
    "logger",
)
#: Keys a resume never compares: where the run lives is its directory; overwrite= is refused with resume=.
_NOT_COMPARED = ("run_dir", "hydra", "overwrite")
_MISSING = object()


class ResumeConflict(ValueError):
    """A resume command line that changes what the run was trained with."""


def override_keys(overrides: Iterable[str]) -> list[str]:
    """Dotted config keys a Hydra command line sets (``+a.b=1`` -> ``a.b``, ``policy=blind`` -> ``policy``)."""
    keys = []
    for o in overrides:
        key = o.split("=", 1)[0].lstrip("+~")
        key = key.split("@", 1)[0]  # group@package=option: the group's key
        if key:
            keys.append(key.replace("/", "."))
    return keys


def _select(cfg: Any, path: str) -> Any:
    node = cfg
    for part in path.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return _MISSING
        node = node[part]
    return node


def _leaves(cfg: Mapping, prefix: str = "") -> dict[str, Any]:
    out = {}
    for key, value in cfg.items():
        path = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            out.update(_leaves(value, path + "."))
        else:
            out[path] = value
    return out


def _allowed(path: str) -> bool:
    top = path.split(".", 1)[0]
    return top in RESUME_SETTINGS or top in _NOT_COMPARED


def resume_conflicts(saved: Mapping, new: Mapping, overrides: Sequence[str] | None = None) -> list[str]:
    """Keys whose value in ``new`` differs from the run's ``saved`` config (as written), outside
    :data:`RESUME_SETTINGS`.

    With ``overrides`` (the command line) only the keys it names are compared, so a default
    changed in ``conf/`` since the run started is no conflict; without them (a composed
    config passed to ``train()``) every leaf present in both is. Keys absent from ``saved``
    (added after the run started) are filled from their upgrade value, not compared.
    """
    if overrides is not None:
        out = []
        for key in override_keys(overrides):
            if _allowed(key):
                continue
            old, value = _select(saved, key), _select(new, key)
            if old is not _MISSING and old != value:
                out.append(key)
        return sorted(set(out))
    old, now = _leaves(saved), _leaves(new)
    return sorted(k for k in old.keys() & now.keys() if not _allowed(k) and old[k] != now[k])


def describe_conflicts(keys: Sequence[str], saved: Mapping, new: Mapping, run_dir: str) -> str:
    changes = "; ".join(f"{k}: {_show(_select(saved, k))} -> {_show(_select(new, k))}" for k in keys)
    return (
        f"resume={run_dir!r} continues the run with its own config.yaml; the command line changes "
        f"{', '.join(keys)} ({changes}). A resume may change only: {', '.join(RESUME_SETTINGS)}. "
        "Drop those overrides, or start a new run (run_dir=..., init_from=<this run>) to change them"
    )


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def ignored_in_training(env: EnvConfig, env_defaults: Mapping) -> list[str]:
    """Keys set away from their default that training never reads: ``env.task.*``.

    Args:
        env: the run's checked env config (``TrainConfig.env``).
        env_defaults: the env group's defaults as plain data (``default_env_config()``).
    """
    task, default = dataclasses.asdict(env.task), env_defaults.get("task", {})
    return sorted(f"env.task.{k}" for k in set(task) | set(default) if task.get(k) != default.get(k))
