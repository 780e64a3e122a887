"""One writer per directory: an OS-level lock (``fcntl.flock``) on ``<dir>/.lock``, held for
a training's or an evaluation's whole life in its run or output directory. The OS releases
it when its process ends, however it ends (``kill -9`` included), so a lock is never stale;
the file keeps the last holder's pid and host, which a refused second writer names."""

from __future__ import annotations

import fcntl
import os
import socket
import time
from pathlib import Path

LOCK_FILE = ".lock"


class RunDirBusy(RuntimeError):
    """Another process holds the run directory's lock."""


#: What a refused training is told to do.
TRAINING_ADVICE = "wait for that run to end (or stop it: it checkpoints and exits), then resume= it"


class RunDirLock:
    """The lock of ``run_dir`` (created where missing).

    Args:
        run_dir: the directory a training or an evaluation writes into.
        kind: what the directory is, for the refusal (``"run"``, ``"output"``).
        advice: what a refused second writer should do.
    """

    def __init__(self, run_dir: str | os.PathLike, kind: str = "run", advice: str = TRAINING_ADVICE):
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / LOCK_FILE
        self.kind, self.advice = kind, advice
        self._file = None

    def acquire(self) -> "RunDirLock":
        """Take the lock, or raise :class:`RunDirBusy` naming the holder, without waiting."""
        self.run_dir.mkdir(parents=True, exist_ok=True)
        f = open(self.path, "a+")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "another process"
            f.close()
            raise RunDirBusy(
                f"{self.kind} directory {str(self.run_dir)!r} is in use by {holder}; {self.advice}"
            ) from None
        f.seek(0)
        f.truncate()
        f.write(f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
        f.flush()
        self._file = f
        return self

    def release(self) -> None:
        if self._file is not None:
            fcntl.flock(self._file, fcntl.LOCK_UN)
            self._file.close()
            self._file = None

    def __enter__(self) -> "RunDirLock":
        return self if self._file is not None else self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
