"""Safe, checksummed files: what every policy file and training checkpoint is written and read with.

* **Integrity.** ``save_checked`` stores, beside the payload's own keys, ``"checksum"``: the
  SHA-256 of everything else in it (tensor bytes, dtypes and shapes, and every plain value,
  keys included). ``load_checked`` recomputes it and refuses a file whose contents no longer
  match (flipped bytes inside a tensor load silently otherwise: ``torch.load`` does not
  check them). Files written before checksums existed load with a warning.
* **No code on load.** Files are read with ``torch.load(weights_only=True)``: tensors, plain
  containers and the types of :data:`SAFE_GLOBALS` only, so a crafted pickle that would run
  code when unpickled is refused instead of executed.
* **Atomic writes.** ``atomic_save`` writes a temporary file beside the target, syncs it and
  renames it over the target: a kill at any moment leaves either the old or the new file.
  ``remove_stale_temporaries`` deletes the temporary files of processes that no longer run.
"""

from __future__ import annotations

import hashlib
import os
import re
import struct
import warnings
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import torch

try:
    from numpy._core import multiarray as np_multiarray
except ImportError:  # numpy < 2
    from numpy.core import multiarray as np_multiarray

__all__ = [
    "CHECKSUM_KEY",
    "SAFE_GLOBALS",
    "IntegrityError",
    "WriteError",
    "atomic_save",
    "last_checkpoint",
    "load_checked",
    "payload_checksum",
    "remove_stale_temporaries",
    "save_checked",
    "with_checksum",
]

CHECKSUM_KEY = "checksum"


def last_checkpoint(run_dir: str | os.PathLike) -> Path:
    """Where a training run keeps everything it needs to continue: ``<run_dir>/checkpoints/last.pt``."""
    return Path(run_dir) / "checkpoints" / "last.pt"


def fork_checkpoint(fork_from: str | os.PathLike | None) -> Path | None:
    """The ``last.pt`` a fork (``fork_from=``) starts from: ``fork_from`` itself where it is a
    file, else its run directory's; None without a fork."""
    if fork_from is None:
        return None
    path = Path(fork_from)
    return path if path.is_file() else last_checkpoint(path)


#: Types a file may hold beyond tensors and plain containers (torch's weights-only default):
#: numpy arrays, which checkpoints written before this module held (numpy's RNG state; torch's
#: documented allow-list for them). New files hold tensors and plain containers only.
SAFE_GLOBALS: list = [np_multiarray._reconstruct, np.ndarray, np.dtype, type(np.dtype(np.uint32))]
_TMP = re.compile(r"^\..+\.tmp-(\d+)$")


class IntegrityError(ValueError):
    """A file that fails its checksum or is not a safe weights-only torch file."""


def _feed(h, obj: Any) -> None:
    """Feed ``obj`` into the hash ``h`` in a canonical, type-tagged order."""
    if isinstance(obj, torch.Tensor):
        t = obj.detach().cpu().contiguous()
        h.update(f"T{t.dtype}{tuple(t.shape)}".encode())
        h.update((t.to(torch.uint8) if t.dtype == torch.bool else t).reshape(-1).view(torch.uint8).numpy().tobytes())
    elif isinstance(obj, Mapping):
        h.update(f"D{len(obj)}".encode())
        for key in sorted(obj, key=repr):
            _feed(h, key)
            _feed(h, obj[key])
    elif isinstance(obj, (list, tuple)):
        h.update(f"{'L' if isinstance(obj, list) else 'U'}{len(obj)}".encode())
        for item in obj:
            _feed(h, item)
    elif isinstance(obj, float):
        h.update(b"F" + struct.pack("<d", obj))
    elif obj is None or isinstance(obj, (bool, int, str, bytes)):
        h.update(f"{type(obj).__name__}:{obj!r};".encode())
    else:
        raise TypeError(f"cannot checksum a value of type {type(obj).__name__}: {obj!r:.80}")


def payload_checksum(payload: Mapping) -> str:
    """SHA-256 (hex) of a payload without its ``checksum`` entry."""
    h = hashlib.sha256()
    _feed(h, {k: v for k, v in payload.items() if k != CHECKSUM_KEY})
    return h.hexdigest()


def with_checksum(payload: Mapping) -> dict:
    """A copy of ``payload`` carrying its checksum."""
    out = {k: v for k, v in payload.items() if k != CHECKSUM_KEY}
    out[CHECKSUM_KEY] = {"algorithm": "sha256", "value": payload_checksum(out)}
    return out


class WriteError(OSError):
    """A file could not be written (a full disk, a quota, a read-only or forbidden place); the
    message names the file, the error and the free space, and the previous file is intact."""


def write_error(path: Path, err: BaseException) -> WriteError:
    """:class:`WriteError` for ``err`` raised while writing ``path``."""
    import shutil

    import errno as errnos

    code = err.errno if isinstance(err, OSError) else None
    reason = os.strerror(code) if code else str(err).splitlines()[0]
    try:
        free_bytes = shutil.disk_usage(path.parent).free
        free = f"{free_bytes / 1e6:.1f} MB free there"
    except OSError:
        free_bytes, free = None, "free space unknown"
    if code is None and free_bytes is not None and free_bytes < 2**20:  # torch's short write: the disk is full
        code, reason = errnos.ENOSPC, f"{os.strerror(errnos.ENOSPC)} (torch: {reason})"
    return WriteError(code, f"could not write {str(path)!r}: {reason}; {free}; the previous file, if any, is intact")


def _is_write_failure(err: BaseException) -> bool:
    """An ``OSError``, or torch's ``RuntimeError`` for a write that ran out of room (its zip
    writer reports a short write as ``unexpected pos`` / ``file write failed``)."""
    text = str(err)
    return isinstance(err, OSError) or "unexpected pos" in text or "file write failed" in text


def atomic_save(obj: Any, path: str | os.PathLike) -> None:
    """``torch.save`` to a temporary file, sync, then rename: a kill never leaves a torn file.
    A failed write (a full disk, ...) raises :class:`WriteError` and leaves ``path`` as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            torch.save(obj, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except (OSError, RuntimeError) as err:
        if isinstance(err, WriteError) or not _is_write_failure(err):
            raise
        raise write_error(path, err) from err
    finally:
        if tmp.exists():  # an exception (or KeyboardInterrupt) mid-write: no stale file
            tmp.unlink()


def save_checked(payload: Mapping, path: str | os.PathLike) -> None:
    """``atomic_save`` of ``payload`` with its checksum."""
    atomic_save(with_checksum(payload), path)


def _verify(payload: Any, path: str) -> None:
    if not isinstance(payload, Mapping):
        return
    stored = payload.get(CHECKSUM_KEY)
    if stored is None:
        warnings.warn(
            f"{path!r} carries no checksum (written before checksums existed); its contents cannot be verified",
            stacklevel=3,
        )
    else:
        actual = payload_checksum(payload)
        if not isinstance(stored, Mapping) or stored.get("value") != actual:
            raise IntegrityError(
                f"{path!r} is corrupted: its contents do not match the checksum it was "
                f"saved with (stored {stored.get('value') if isinstance(stored, Mapping) else stored!r}, "
                f"computed {actual}); use another copy"
            )
    for value in payload.values():  # a checkpoint embeds a policy file that carries its own
        if isinstance(value, Mapping) and CHECKSUM_KEY in value:
            _verify(value, path)


def load_checked(path: str | os.PathLike) -> Any:
    """Load a file written by :func:`save_checked` (weights only) and verify its checksum.

    Raises:
        IntegrityError: the file is not a weights-only torch file (e.g. a pickle that would
            run code), or its contents do not match its checksum. Both name the file.
    """
    path = str(path)
    try:
        with torch.serialization.safe_globals(SAFE_GLOBALS):
            payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - unreadable or unsafe: the same refusal
        raise IntegrityError(
            f"{path!r} is not a readable weights-only torch file (refused: loading it "
            f"could run code, or it is damaged): {str(err).splitlines()[0][:300]}"
        ) from err
    _verify(payload, path)
    return payload


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Delete ``.<name>.tmp-<pid>`` files of ``folder`` whose process no longer runs (left by
    a kill during an atomic write); returns what was removed."""
    removed = []
    folder = Path(folder)
    if not folder.is_dir():
        return removed
    for entry in folder.iterdir():
        m = _TMP.match(entry.name)
        if m and entry.is_file() and not _alive(int(m.group(1))):
            entry.unlink()
            removed.append(entry)
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return False  # our own leftovers from an earlier, failed write
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
