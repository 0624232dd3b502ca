"""What the daemons (cerberus-player, cerberus-sim) share at their start: the log's format, and a clean stop on
SIGINT or SIGTERM (the event their loop watches)."""

from __future__ import annotations

import logging
import signal
import threading

LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"


def start_daemon(log_level: str) -> threading.Event:
    """Log at `log_level` (DEBUG, INFO, WARNING, ERROR) in LOG_FORMAT; the event SIGINT and SIGTERM set."""
    logging.basicConfig(level=log_level, format=LOG_FORMAT)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    return stop
