"""StationRecorder: the station records what it receives from its player into a new log.

It is a PlayerLink envelope handler: every monitor message the link receives goes,
while recording, to a player.recorder.LogRecorder (its own thread and bounded queue,
so the link never waits on the disk). The wall time recorded is the player's (the
envelope's `t`). Session messages (command results, errors) are not recorded.
"""

from __future__ import annotations

import threading
from pathlib import Path

from player.recorder import QUEUE_BYTES, LogRecorder
from protocol.codec import Envelope
from protocol.messages import Command, CommandResult, Error, Hello, Subscribe, Welcome

DEFAULT_DIRECTORY = Path("logs")
SESSION_TYPES = frozenset(cls.TYPE for cls in (Hello, Welcome, Error, Subscribe, Command, CommandResult))


class StationRecorder:
    """Start and stop recordings into `directory` (created when the first one starts)."""

    def __init__(self, directory: str | Path = DEFAULT_DIRECTORY, queue_bytes: int = QUEUE_BYTES) -> None:
        """`queue_bytes`: what each recording may hold waiting for the disk (more is dropped and counted)."""
        self.directory = Path(directory)
        self._queue_bytes = queue_bytes
        self._lock = threading.Lock()
        self._recorder: LogRecorder | None = None
        self.last: LogRecorder | None = None  # the recording in progress, or the one that ended last

    @property
    def recording(self) -> bool:
        with self._lock:
            return self._recorder is not None

    def start(self) -> Path:
        """Start a new recording (LogError if the directory cannot be written); its path. Already recording:
        the current path."""
        with self._lock:
            if self._recorder is None:
                self._recorder = self.last = LogRecorder(
                    self.directory, queue_bytes=self._queue_bytes, metadata={"recorded_by": "station"}
                )
            return self._recorder.path

    def stop(self) -> Path | None:
        """Finish the recording (its footer written); its path, None if none was running."""
        with self._lock:
            recorder, self._recorder = self._recorder, None
        return recorder.stop() if recorder is not None else None

    def on_envelope(self, envelope: Envelope, received: float) -> None:
        """PlayerLink envelope handler: record `envelope` if recording and it is monitor data."""
        recorder = self._recorder
        if recorder is not None and envelope.message.TYPE not in SESSION_TYPES:
            recorder.record(envelope.message, wall_time=envelope.t)

    def describe(self) -> str:
        """One line for people: what is (or was last) recorded."""
        r = self.last
        if r is None:
            return f"not recording (logs go to {self.directory})"
        size = r.path.stat().st_size / 1e6 if r.path.exists() else 0.0
        verb = "recording" if self.recording else "recorded"
        text = f"{verb} {r.path.name}: {sum(r.counts.values())} messages, {size:.1f} MB"
        if r.dropped:
            text += f", {r.dropped} dropped"
        if r.error:
            text += f", stopped: {r.error}"
        return text
