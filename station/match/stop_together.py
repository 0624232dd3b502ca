"""Stop child daemons all together: SIGTERM to each at once, SIGKILL to those not gone after one grace.

A player compiling numba code may run its SIGTERM handler only when the compiler is done, minutes on a cold cache
and busy cores (issue 15); stopped one after the other, each such player cost a whole grace (40 s with 8). The match
and the challenge stop their players with this one function. Each is waited for: no zombie is left.
"""

from __future__ import annotations

import logging
import subprocess
import time
from collections.abc import Iterable

from station.player_process import DaemonProcess

log = logging.getLogger("station.match")


def stop_together(daemons: Iterable[DaemonProcess], grace: float) -> None:
    """SIGTERM to every daemon of `daemons` still running, then SIGKILL to each not gone `grace` s later (named in
    a warning); every one is reaped."""
    running = [(d.name, d.process) for d in daemons if d.process is not None and d.process.poll() is None]
    for _, process in running:
        process.terminate()
    deadline = time.monotonic() + grace
    for name, process in running:
        try:
            process.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            log.warning("%s (pid %d) still running %g s after SIGTERM: killed", name, process.pid, grace)
            process.kill()
            process.wait()
