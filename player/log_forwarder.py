"""LogForwarder: the player's log records handed on to a link (the stations as TextLog, the console's sessions)."""

from __future__ import annotations

import logging
from collections.abc import Callable

from player.outlets import Sink
from protocol.messages import TextLog

#: What a link does with a record: given the player's time (s) and the record.
Send = Callable[[float, logging.LogRecord], None]


class LogForwarder(logging.Handler):
    """A logging handler that hands each record at `level` or above, stamped with `clock()` (the player's time, s),
    to `send`. It never blocks on a peer (the links queue and drop) and never raises into the code that logged."""

    def __init__(self, send: Send, clock: Callable[[], float], level: int) -> None:
        super().__init__(level)
        self.send = send
        self.clock = clock

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.send(self.clock(), record)
        except Exception:  # a log handler must never raise into the caller
            self.handleError(record)


def text_log_handler(sink: Sink, clock: Callable[[], float]) -> LogForwarder:
    """A handler that publishes INFO records and above on `sink` (the dock, or the Core's outlets) as TextLog
    messages, stamped with `clock()`, the player's time (s)."""

    def send(at: float, record: logging.LogRecord) -> None:
        sink.publish(TextLog(at, record.levelname, record.name, record.getMessage()))

    return LogForwarder(send, clock, logging.INFO)
