"""Graceful stop on SIGINT / SIGTERM: the training loop finishes its iteration, then stops.

``StopRequest`` is a context manager that, in the main thread, replaces the handlers of
SIGINT and SIGTERM with one that records the signal (``requested``) and returns, so that
the loop can finish the iteration it is in, write its checkpoint and leave. A second signal
abandons the iteration at once (``KeyboardInterrupt``): for a user who does not want to
wait; the checkpoint of the last finished iteration stays. The previous handlers come back
on exit. Worker processes ignore both (``ignore_interrupts``): Ctrl-C in a terminal or a
scheduler's SIGTERM reaches the whole process group, and the learner, not each worker,
decides when to stop (and shuts the workers down).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from typing import Callable, Iterator

__all__ = [
    "EXIT_STATUS",
    "StopRequest",
    "exit_on_interrupt",
    "exits_if_interrupted",
    "ignore_interrupts",
    "imports_done",
]

SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: The shell's convention: 128 + the signal number (130 for SIGINT, 143 for SIGTERM).
EXIT_STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}


class StopRequest:
    """Records SIGINT/SIGTERM while active; ``requested`` is the first signal or ``None``."""

    def __init__(self) -> None:
        self.requested: signal.Signals | None = None
        self._previous: dict = {}

    def _handle(self, signum, frame) -> None:
        if self.requested is not None:
            raise KeyboardInterrupt(f"second {signal.Signals(signum).name}: abandoning the iteration")
        self.requested = signal.Signals(signum)

    @property
    def exit_status(self) -> int:
        return EXIT_STATUS[self.requested] if self.requested is not None else 0

    def __enter__(self) -> "StopRequest":
        if threading.current_thread() is threading.main_thread():  # signal handlers live there only
            for sig in SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}


def exit_on_interrupt(prog: str, what: str) -> None:
    """Until a run installs its own handling (:class:`StopRequest`), SIGINT or SIGTERM ends the
    program with one line, ``"<prog>: interrupted by SIGINT <what>"``, and 130 / 143, instead
    of the traceback of whatever was loading. While the entry point imports its modules (until
    :func:`imports_done`) the handler leaves at once (``os._exit``): nothing of the run exists
    yet, and an exception raised inside an extension module's initialisation can abort the
    interpreter (SIGABRT during ``import torch``). After that it raises ``SystemExit``, so
    ``finally`` blocks and context managers clean up. A signal ignored at start (a background
    job's SIGINT) stays ignored.

    Args:
        prog: the program's name, e.g. ``"sparsevis.train"``.
        what: the rest of the line, e.g. ``"during start-up; nothing was trained"``.
    """

    def handle(signum, frame) -> None:
        sig = signal.Signals(signum)
        _received.append(sig)
        print(f"{prog}: interrupted by {sig.name} {what}", file=sys.stderr, flush=True)
        if _importing:
            os._exit(EXIT_STATUS[sig])
        raise SystemExit(EXIT_STATUS[sig])

    global _importing
    _importing = True
    if threading.current_thread() is threading.main_thread():
        for sig in SIGNALS:
            if signal.getsignal(sig) is not signal.SIG_IGN:
                signal.signal(sig, handle)


def imports_done() -> None:
    """The entry point's imports are done: from now on :func:`exit_on_interrupt`'s handler
    raises ``SystemExit`` (clean-up runs) instead of leaving at once."""
    global _importing
    _importing = False


#: Whether the entry point is still importing (see :func:`exit_on_interrupt`).
_importing = False
#: The signals ``exit_on_interrupt``'s handler received in this process.
_received: list[signal.Signals] = []


@contextlib.contextmanager
def exits_if_interrupted() -> Iterator[None]:
    """Around start-up work: an exception raised after ``exit_on_interrupt``'s handler ran
    becomes that handler's exit (its line is printed already). Python can wrap the handler's
    ``SystemExit`` in another exception, e.g. a ``RuntimeError`` when the signal lands in a
    class body's ``__set_name__`` while a module (matplotlib) is imported; a library can
    re-raise it with a message as its code (dm_control's MJCF parser: ``SystemExit("Line 15:
    error while parsing element <default>: … 143")``, which would exit with status 1)."""
    try:
        yield
    except BaseException as exc:
        if not _received:
            raise
        status = EXIT_STATUS[_received[-1]]
        if isinstance(exc, SystemExit) and exc.code == status:
            raise
        raise SystemExit(status) from None


def ignore_interrupts(fn: Callable, *args, **kwargs):
    """Ignore SIGINT and SIGTERM in this (worker) process, then ``fn(*args, **kwargs)``.

    The learner shuts its workers down when it stops; a worker killed by the signal instead
    would leave its temporary files (``/tmp/pymp-*``). A worker whose learner died (kill -9)
    exits when it finds its pipe closed."""
    for sig in SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    return fn(*args, **kwargs)
