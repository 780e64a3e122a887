"""The run directory before the loop starts: the resumed run's config, a new run's
directory (refusal, ``overwrite=true``, stale temporaries, the resolved config) and
``prepare`` (every check of a run, then its directory)."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Mapping, Sequence

from omegaconf import OmegaConf

from sparsevis.checkpoint import remove_stale_temporaries
from sparsevis.config import load_yaml
from sparsevis.run_config import RESUME_SETTINGS, ResumeConflict, describe_conflicts, override_keys, resume_conflicts
from sparsevis.training.checks import check_config
from sparsevis.run_lock import RunDirLock


def resumed_config(run_dir: Path, cfg: Mapping, overrides: Sequence[str] | None = None) -> dict:
    """The config a resumed run continues with: its saved ``config.yaml`` (the task, the
    networks, PPO and the curriculum stay those it was trained with), with the budget and
    run-time settings of ``RESUME_SETTINGS`` from the new command line (the budget always,
    the others where it names them; ``_takes_new``). Any other key the
    command line changes is refused, naming it (``run_config.resume_conflicts``)."""
    if not run_dir.exists():
        raise FileNotFoundError(f"resume={str(run_dir)!r} does not exist")
    path = run_dir / "config.yaml"
    if not path.exists():
        raise FileNotFoundError(
            f"resume={str(run_dir)!r} holds no config.yaml: not a training run "
            "directory (a run writes config.yaml, then checkpoints/last.pt)"
        )
    try:
        saved = load_yaml(path)
    except Exception as err:  # YAML's and OmegaConf's parse errors have no common base
        raise ValueError(
            f"resume={str(run_dir)!r}: its config.yaml is not readable ({str(err).splitlines()[0]}); "
            "the run's config is also saved in checkpoints/last.pt (its 'config' entry) and in config.resume-*.yaml"
        ) from None
    if not isinstance(saved, dict):
        raise ValueError(f"resume={str(run_dir)!r}: its config.yaml holds {type(saved).__name__}, not a mapping")
    conflicts = resume_conflicts(saved, cfg, overrides)
    if conflicts:
        raise ResumeConflict(describe_conflicts(conflicts, saved, cfg, str(run_dir)))
    # Runs saved before algo.advantage_every_epoch existed recomputed GAE every epoch.
    saved.setdefault("algo", {}).setdefault("advantage_every_epoch", True)
    return {**saved, **{k: cfg[k] for k in RESUME_SETTINGS if k in cfg and _takes_new(k, saved, overrides)}}


#: The budget is the command line's (none given: none), so that ``resume=DIR`` alone continues
#: a run that stopped at its budget; how a run records itself stays the run's own unless named.
_BUDGET = ("resume", "total_frames", "max_hours")


def _takes_new(key: str, saved: Mapping, overrides: Sequence[str] | None) -> bool:
    """Whether a resume takes ``key`` from the new config: the budget always, a recording
    setting (``snapshot_every``, ``checkpoint_every``, ``progress``, ...) only where the
    command line names it or the run saved none (without ``overrides``: always)."""
    if key in _BUDGET or overrides is None or key not in saved:
        return True
    return any(k == key or k.startswith(key + ".") for k in override_keys(overrides))


#: What a run writes into its directory; ``overwrite=true`` removes these (and only these).
RUN_FILES = ("train_log.csv", "checkpoints", "logs", "config.yaml", "config.resume-*.yaml")


def _holds_run(run_dir: Path) -> bool:
    return (run_dir / "checkpoints").exists() or (run_dir / "train_log.csv").exists()


def refuse_existing_run(run_dir: Path, resuming: bool, overwrite: bool) -> None:
    """A new run (neither resumed nor ``overwrite``) never starts over an existing one."""
    if not resuming and not overwrite and _holds_run(run_dir):
        raise FileExistsError(
            f"run directory {str(run_dir)!r} already holds a run; continue it with "
            f"resume={str(run_dir)}, replace it with overwrite=true, or choose another run_dir="
        )


def prepare_run_dir(run_dir: Path, cfg: Mapping, resuming: bool, overwrite: bool = False) -> None:
    """Refuse to start a new run where one exists (unless ``overwrite``: its files are
    removed); clean temporary files of killed writes; write the resolved config."""
    refuse_existing_run(run_dir, resuming, overwrite)
    if overwrite and _holds_run(run_dir):
        import shutil

        for pattern in RUN_FILES:
            for path in run_dir.glob(pattern):
                shutil.rmtree(path) if path.is_dir() else path.unlink()
    run_dir.mkdir(parents=True, exist_ok=True)
    for folder in (run_dir, run_dir / "checkpoints"):
        remove_stale_temporaries(folder)
    name = "config.yaml" if not resuming else f"config.resume-{time.strftime('%Y%m%d-%H%M%S')}.yaml"
    (run_dir / name).write_text(OmegaConf.to_yaml(OmegaConf.create(dict(cfg))))


def prepare(cfg: Mapping, run_dir: str | os.PathLike, overrides: Sequence[str] | None = None):
    """Every check of a run, then its directory: ``(settings, run_dir, curriculum, resuming,
    lock)``, ``settings`` the run's :class:`~sparsevis.schema.TrainConfig` (a resume's: its saved
    config with the new budget), ``lock`` the directory's :class:`RunDirLock`, held (release it
    when the run ends).

    Raises (``ValueError``, ``FileNotFoundError``, ``FileExistsError``, ``RunDirBusy`` where
    another process trains in the directory) before anything is written or simulated.
    ``overrides``: the command line, for the resume rules."""
    resuming = cfg.get("resume") is not None
    overwrite = cfg.get("overwrite", False)
    if not isinstance(overwrite, bool):
        raise ValueError(f"overwrite={overwrite!r} must be true or false")
    if resuming and overwrite:
        raise ValueError("overwrite=true replaces a run and resume= continues one; give one of them")
    run_dir = Path(cfg["resume"] if resuming else run_dir)  # a resumed run continues in its own directory
    if resuming:  # (the saved config's own overwrite= is history, never acted on again)
        cfg = {**resumed_config(run_dir, cfg, overrides), "overwrite": False}
    settings, curriculum = check_config(cfg)
    refuse_existing_run(run_dir, resuming, overwrite)
    lock = RunDirLock(run_dir).acquire()  # before anything is written: one writer per directory
    try:
        prepare_run_dir(run_dir, cfg, resuming, overwrite)
    except BaseException:
        lock.release()
        raise
    return settings, run_dir, curriculum, resuming, lock
