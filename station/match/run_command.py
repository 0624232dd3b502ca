"""How `cerberus match` and `cerberus challenge` run their job and report its end (one exit-status rule for both)."""

from __future__ import annotations

import logging
import signal
import sys
from collections.abc import Callable

STOPPED = 130  # exit status after Ctrl-C (128 + SIGINT), as a shell reports it
FAILED = 1  # exit status after a RuntimeError (a world or a player that would not start, a lost link, ...)


def run_command(command: str, job: Callable[[], str]) -> int:
    """Run `job` (it starts the world and the players, plays, and returns its result's line) with the match's
    progress shown; print the line and return 0, or name `command` and the reason on stderr and return FAILED
    on a RuntimeError, STOPPED on Ctrl-C (every process the job started is stopped by then)."""
    logging.getLogger("station.match").setLevel(logging.INFO)
    # A background job of a shell script (and a test suite run as one) inherits SIGINT ignored, and Python then
    # sets no handler: Ctrl-C (kill -INT) did nothing and the match ran on (issue 15). Ours, whatever we inherit.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        line = job()
    except KeyboardInterrupt:
        print(f"cerberus {command}: stopped (every process it started is stopped)", file=sys.stderr)
        return STOPPED
    except RuntimeError as exc:
        print(f"cerberus {command}: {exc}", file=sys.stderr)
        return FAILED
    print(line, flush=True)
    return 0
