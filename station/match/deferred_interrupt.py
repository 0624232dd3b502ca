"""Ctrl-C held back while the match spawns a child: every process it starts is one it knows, and so stops.

A SIGINT raises KeyboardInterrupt at the main thread's next bytecode, which may be inside `subprocess.Popen`
after the fork, while it waits for the child's exec: the child runs, but the Popen never returns, so the match
does not know it and cannot stop it (issue 15: the Ctrl-C test counts a forked child as started). Inside
`deferred_interrupt()` a SIGINT is only noted; it is raised on leaving, once the child is in the match's books.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def deferred_interrupt() -> Iterator[None]:
    """A SIGINT received inside is raised as KeyboardInterrupt on leaving (at once, on the main thread only: a
    signal handler can be set there only, and only there does a SIGINT raise)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: received.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if received:
        raise KeyboardInterrupt
