"""PPO through the paper's curriculum: ``python -m sparsevis.train [key=value ...]``, the Hydra
front of ``sparsevis/training/`` (checks, factories, the PPO update, the loop). It composes
``conf/train.yaml``, runs every check before any work (one line and exit 2 on bad input),
holds the run directory's lock, trains, and on SIGINT / SIGTERM stops after the iteration
with the command that continues the run. What a run directory holds, resume, fork and the
budget: docs/runs.md."""

from __future__ import annotations

import errno
import os
import time
from pathlib import Path

if __name__ == "__main__":  # training renders nothing: no GL backend, no GLFW warning without a display
    os.environ.setdefault("MUJOCO_GL", "disable")
    from sparsevis.interrupt import exit_on_interrupt

    exit_on_interrupt("sparsevis.train", "during start-up; nothing was trained")

import torch  # noqa: E402,F401  - before dm_control (see the notes on an EGL import-order crash)
from omegaconf import DictConfig, OmegaConf  # noqa: E402

# torchrl loads before any sparsevis module, as it did before the split: a dependency of
# sparsevis.curriculum turns DeprecationWarnings on ("always"), and torchrl.collectors'
# import-time deprecation warnings would then print on every run (and before a refusal).
import tensordict  # noqa: E402,F401
import torchrl.collectors  # noqa: E402,F401
import torchrl.envs  # noqa: E402,F401
import torchrl.objectives.value  # noqa: E402,F401

from sparsevis.checkpoint import WriteError, last_checkpoint  # noqa: E402
from sparsevis.config import plain_config  # noqa: E402
from sparsevis.interrupt import StopRequest, exits_if_interrupted, imports_done  # noqa: E402
from sparsevis.training.loop import _train, train  # noqa: E402,F401  - train: the Python entry point, as before the split
from sparsevis.training.run_dir import prepare  # noqa: E402
from sparsevis.run_lock import RunDirBusy  # noqa: E402
from sparsevis.schema.options import group_listing  # noqa: E402

imports_done()  # a start-up interrupt from here on raises SystemExit (the run directory is cleaned up)

#: What a write may fail with that the user can act on: a full disk or quota, a read-only or forbidden place.
WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES)

if not OmegaConf.has_resolver("sv_run_dir"):
    # hydra.run.dir: the run to resume if given, else run_dir.
    OmegaConf.register_new_resolver("sv_run_dir", lambda resume, run_dir: resume or run_dir)


def main() -> None:
    import sys

    import hydra
    from hydra.core.hydra_config import HydraConfig

    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(USAGE.format(groups=group_listing()))
        sys.exit(0)

    @hydra.main(config_path="pkg://sparsevis.conf", config_name="train", version_base="1.3")
    def _app(cfg: DictConfig) -> None:
        plain = plain_config(cfg)
        hc = HydraConfig.get()
        out_dir = Path(hc.runtime.output_dir)
        try:
            with exits_if_interrupted():
                prepared = prepare(plain, out_dir, list(hc.overrides.task))
        except SystemExit:  # interrupted during the checks (exit_on_interrupt)
            _remove_if_made_for_us(out_dir)
            raise
        except (ValueError, FileNotFoundError, FileExistsError, RunDirBusy) as err:
            _remove_if_made_for_us(out_dir)
            print(f"sparsevis.train: error: {err}", file=sys.stderr)
            sys.exit(2)
        settings, run_dir, curriculum, resuming, lock = prepared
        with lock, StopRequest() as stop_request:
            try:
                counters = _train(settings, run_dir, curriculum, resuming, stop_request)
            except OSError as err:  # a full disk, ...: one line, the last checkpoint intact
                if not isinstance(err, WriteError) and err.errno not in WRITE_ERRNOS:
                    raise
                what = err.strerror if isinstance(err, WriteError) else f"{err.filename or run_dir}: {err.strerror}"
                print(f"sparsevis.train: error: {what}; make room, then resume={run_dir}", file=sys.stderr)
                sys.exit(1)
            except KeyboardInterrupt:  # a second signal: the iteration in flight is abandoned
                kept = last_checkpoint(run_dir)
                print(
                    "stopped, the iteration in flight abandoned; "
                    + (
                        f"continue from the last checkpoint with: python -m sparsevis.train resume={run_dir}"
                        if kept.exists()
                        else f"no checkpoint yet: python -m sparsevis.train resume={run_dir} starts the run over"
                    ),
                    file=sys.stderr,
                )
                sys.exit(stop_request.exit_status or 130)
        if stop_request.requested is None and not curriculum.finished:  # total_frames or max_hours
            print(
                f"reached its budget at {counters['frames']} frames, {counters['wall_time_s'] / 3600:.2f} h; continue "
                f"with: python -m sparsevis.train resume={run_dir} and a larger total_frames or max_hours",
                file=sys.stderr,
            )
        if stop_request.requested is not None:
            print(
                f"stopped at {counters['frames']} frames; continue with: python -m sparsevis.train resume={run_dir}",
                file=sys.stderr,
            )
            sys.exit(stop_request.exit_status)

    _app()


USAGE = """\
usage: python -m sparsevis.train [key=value ...]      (every key of conf/train.yaml; -m sweeps)

  run_dir=DIR         where the run is written (default runs/<date>); refused if it holds a run
  resume=DIR          continue the run in DIR (its own config; may change only the budget,
                      checkpointing, progress, device, collector and logger)
  overwrite=true      replace the run in run_dir (its log, checkpoints and configs)
  total_frames=N      stop after N frames in all (default: when the curriculum finishes)
  max_hours=H         stop after H hours of wall-clock time
  checkpoint_every=K  iterations between periodic checkpoints (checkpoints/last.pt)
  snapshot_every=K    iterations between kept policy snapshots (checkpoints/frames_<N>.pt)
  seed=S  stage=NAME  init_from=POLICY  policy=blind  env.num_envs=N  collector.workers=N|auto
  env.backend=warp  device=cpu|cuda  +gpu=warp   (MuJoCo Warp worlds on one device; docs/warp.md)

Ctrl-C / SIGTERM: the current iteration finishes, checkpoints/last.pt is written, exit 130 / 143.

Config groups (group=option; +group=option for an optional one):
{groups}

python -m sparsevis.train --cfg job [key=value ...] prints the composed config.
"""


def _remove_if_made_for_us(folder: Path) -> None:
    """Hydra creates the run directory before the checks run: remove it again if it is empty
    and was made by this process (refused configs leave nothing behind)."""
    try:
        if folder.is_dir() and not any(folder.iterdir()) and folder.stat().st_mtime >= _STARTED:
            folder.rmdir()
    except OSError:
        pass


_STARTED = time.time() - 1.0  # st_mtime has coarse resolution on some file systems


if __name__ == "__main__":
    main()
