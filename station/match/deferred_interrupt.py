"""Ctrl-C held back while the match spawns a child: every process it starts is one it knows, and so stops.

A SIGINT raises KeyboardInterrupt at the main thread's next bytecode, which may be inside `subprocess.Popen`
after the fork, while it waits for the child's exec: the child runs, but the Popen never returns, so the match
does not know it and cannot stop it (issue 15: the Ctrl-C test counts a forked child as started). Inside
`deferred_interrupt()` a SIGINT is only noted; on leaving it goes to the handler that was there before: the
match's stop (its cleanup runs inside one too) is not cut short by a second Ctrl-C, and is stopped all the same.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType


@contextmanager
def deferred_interrupt() -> Iterator[None]:
    """A SIGINT received inside is handed on leaving to the handler before (at once, on the main thread only: a
    signal handler can be set there only, and only there does a SIGINT raise): a Python handler is called (the
    default one raises KeyboardInterrupt), SIG_IGN does nothing, SIG_DFL raises KeyboardInterrupt. If the body
    raised, a noted SIGINT is not lost: the handler's KeyboardInterrupt is raised with the body's error as its
    context (the command exits STOPPED, not FAILED); without one, the body's error goes on."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []

    def note(signum: int, _frame: FrameType | None) -> None:
        received.append(signum)

    previous = signal.signal(signal.SIGINT, note)
    try:
        yield
    except BaseException:
        signal.signal(signal.SIGINT, previous)
        if received:
            _hand_on(previous)  # raising here chains the body's error as the context
        raise
    signal.signal(signal.SIGINT, previous)
    if received:
        _hand_on(previous)


def _hand_on(previous: object) -> None:
    """One SIGINT to `previous` (what signal.signal returned), as if it had come now."""
    if previous is signal.SIG_IGN:
        return
    if callable(previous):
        previous(signal.SIGINT, None)
        return
    raise KeyboardInterrupt  # SIG_DFL, or a handler not set from Python (None)
