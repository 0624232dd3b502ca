"""The scheduling policies of a process's threads, for the tests that check a writer thread runs as a batch thread."""

from __future__ import annotations

import os
import threading

import pytest

from protocol.tcp_server import schedule_as_batch


def require_batch_scheduling() -> None:
    """Skip the calling test where a thread cannot be scheduled as a batch thread (not Linux, or refused: the
    writers then run with the default scheduling)."""
    if not hasattr(os, "SCHED_BATCH"):
        pytest.skip("Linux scheduling policies")
    allowed: list[bool] = []
    probe = threading.Thread(target=lambda: allowed.append(schedule_as_batch()), name="batch-probe")
    probe.start()
    probe.join()
    if not allowed[0]:
        pytest.skip("this system refuses SCHED_BATCH to a thread")


def policies(name_prefix: str) -> list[int]:
    """The scheduling policies of the running threads whose names start with `name_prefix` (a thread started
    but not yet running has no native_id; one that ends meanwhile is left out)."""
    found = []
    for thread in threading.enumerate():
        if thread.name.startswith(name_prefix) and thread.is_alive() and thread.native_id is not None:
            try:
                found.append(os.sched_getscheduler(thread.native_id))
            except OSError:
                pass
    return found
