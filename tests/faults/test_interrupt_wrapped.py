"""A start-up interrupt whose ``SystemExit`` Python wraps in another exception still ends
the program with the signal's status: the case a signal during ``import matplotlib`` met
(the handler ran inside a class body's ``__set_name__``, and Python 3.11 re-raised its exit
as ``RuntimeError: Error calling __set_name__``)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from sparsevis import interrupt


@pytest.fixture
def start_up_handlers(monkeypatch):
    monkeypatch.setattr(interrupt, "_received", [])
    previous = {sig: signal.getsignal(sig) for sig in interrupt.SIGNALS}
    interrupt.exit_on_interrupt("test", "during start-up")
    interrupt.imports_done()
    yield
    for sig, handler in previous.items():
        signal.signal(sig, handler)


class _SignalsWhenNamed:
    """A descriptor whose ``__set_name__`` receives SIGTERM, as an import can at any line."""

    def __set_name__(self, owner, name):
        os.kill(os.getpid(), signal.SIGTERM)


def test_a_wrapped_start_up_interrupt_exits_with_the_signals_status(start_up_handlers, capsys):
    with pytest.raises(SystemExit) as exit_:
        with interrupt.exits_if_interrupted():  # (Python 3.11 wraps the handler's exit)
            type("Formatter", (), {"order": _SignalsWhenNamed()})
    assert exit_.value.code == 143
    assert capsys.readouterr().err == "test: interrupted by SIGTERM during start-up\n"


def _parse_like_dm_control():
    """dm_control's MJCF parser re-raises any exception of an element as the same type with
    the line prepended: the handler's ``SystemExit(143)`` becomes ``SystemExit("Line 15: …")``."""
    try:
        os.kill(os.getpid(), signal.SIGTERM)
    except BaseException:
        err_type, err, traceback = sys.exc_info()
        raise err_type(f"Line 15: error while parsing element <default>: {err}").with_traceback(traceback)


def test_an_interrupt_re_raised_with_a_message_exits_with_the_signals_status(start_up_handlers, capsys):
    """Before: the CI's evaluate start-up test ended with status 1 and the parser's line last
    (the signal landed while the robot's MJCF was parsed). Now: 143, the one line."""
    with pytest.raises(SystemExit) as exit_:
        with interrupt.exits_if_interrupted():
            _parse_like_dm_control()
    assert exit_.value.code == 143
    assert capsys.readouterr().err == "test: interrupted by SIGTERM during start-up\n"


def test_an_error_without_an_interrupt_is_left_as_it_is(start_up_handlers):
    with pytest.raises(RuntimeError, match="not an interrupt"):
        with interrupt.exits_if_interrupted():
            raise RuntimeError("not an interrupt")


def test_a_signal_while_importing_leaves_at_once_with_the_line_and_the_status():
    """Before: SIGTERM while ``import torch`` ran raised SystemExit inside torch's extension
    initialisation, and the interpreter aborted (status -6, a C++ traceback). Now the handler
    leaves at once while the entry point imports: the line, then 143."""
    code = (
        "import os, signal\n"
        "from sparsevis import interrupt\n"
        "interrupt.exit_on_interrupt('prog', 'while importing')\n"
        "os.kill(os.getpid(), signal.SIGTERM)\n"
        "print('not reached')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert (done.returncode, done.stdout, done.stderr) == (143, "", "prog: interrupted by SIGTERM while importing\n")
