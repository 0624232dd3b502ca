"""The player's recorder: a LogWriter on its own thread behind a bounded queue.

A loop that must never wait on a disk (the player's Core, the station's link) hands it
messages; the thread writes them to a new time-named log (protocol.log_writer). The
station records with it too (station.recording).
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Collection
from pathlib import Path
from typing import Any

from protocol.errors import ProtocolError
from protocol.log_writer import CHUNK_BYTES, CHUNK_SECONDS, LogWriter, create_log_file
from protocol.schema import Message
from protocol.tcp_server import schedule_as_batch

log = logging.getLogger("player.recorder")

QUEUE_LENGTH = 16384  # messages waiting for the recorder's thread
QUEUE_BYTES = 256 * 1024 * 1024  # bytes waiting for the recorder's thread (about 80 s of raw camera frames)

_STOP = object()


class LogRecorder:
    """A LogWriter on its own thread behind a bounded queue, for a loop that must never wait on a disk.

    `record()` stamps and encodes in the caller's thread (cheap) and queues; when the
    queue is full the message is dropped and counted in `dropped`. A disk error ends
    the recording (`error` says why); it is never raised into the caller.
    """

    def __init__(
        self,
        directory: str | Path,
        streams: Collection[str] | None = None,
        *,
        chunk_bytes: int = CHUNK_BYTES,
        chunk_seconds: float = CHUNK_SECONDS,
        queue_length: int = QUEUE_LENGTH,
        queue_bytes: int = QUEUE_BYTES,
        metadata: dict[str, str] | None = None,
    ) -> None:
        """Creates a new time-named log in `directory`; `streams`: the message types to record (None: all)."""
        path, file = create_log_file(directory)
        self.path = path
        self.streams = frozenset(streams) if streams is not None else None
        self._writer = LogWriter(file, chunk_bytes=chunk_bytes, chunk_seconds=chunk_seconds, metadata=metadata)
        self._writer.path = path
        self._queue: queue.Queue[Any] = queue.Queue(queue_length)
        self._queue_bytes = queue_bytes
        self._queued = 0  # bytes in the queue
        self._lock = threading.Lock()  # guards _queued, dropped, _encode_lock users
        self._encode_lock = threading.Lock()  # one stamper: record() may be called from more than one thread
        self.dropped = 0
        self.refused = 0  # messages that could not be encoded
        self.written = 0
        self.error: str | None = None
        self._running = True
        self._thread = threading.Thread(target=self._run, name=f"log-writer-{path.name}", daemon=True)
        self._thread.start()

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far, per type."""
        return dict(self._writer.counts)

    def wants(self, stream: str) -> bool:
        """Whether a message of `stream` would be recorded."""
        return self._running and (self.streams is None or stream in self.streams)

    def record(self, msg: Message, wall_time: float | None = None) -> None:
        """Queue `msg` for the file if its type is recorded; never blocks, never raises."""
        if not self.wants(msg.TYPE):
            return
        try:
            with self._encode_lock:
                item = self._writer.encode(msg, wall_time)
        except ProtocolError as exc:
            self.refused += 1
            log.error("%s: cannot record %s: %s", self.path, msg.TYPE, exc)
            return
        with self._lock:
            full = self._queued + len(item.data) > self._queue_bytes
            if not full:
                try:
                    self._queue.put_nowait(item)
                    self._queued += len(item.data)
                except queue.Full:
                    full = True
            if full:
                self.dropped += 1
                first = self.dropped == 1
        if full and first:
            log.warning("%s: the disk is not keeping up; dropping log messages", self.path)

    publish = record  # the outlet interface the player's Core publishes to (wants/publish)

    def stop(self, timeout: float = 30.0) -> Path:
        """Write what is queued, close the file, end the thread; the log's path. Safe to call twice."""
        self._running = False
        if self._thread.is_alive():
            self._queue.put(_STOP)  # after everything queued: nothing recorded before stop() is lost
            self._thread.join(timeout)
        return self.path

    def _run(self) -> None:
        schedule_as_batch()  # woken about 13 times a frame while a match records: it must not preempt the Core
        writer = self._writer
        idle = writer.chunk_seconds / 4
        try:
            while True:
                try:
                    item = self._queue.get(timeout=idle)
                except queue.Empty:
                    writer.tick()
                    continue
                if item is _STOP:
                    break
                with self._lock:
                    self._queued -= len(item.data)
                writer.write_encoded(item)
                self.written += 1
        except Exception as exc:  # a full disk, a vanished directory: stop recording, say why
            self.error = f"{type(exc).__name__}: {exc}"
            self._running = False
            log.error("%s: recording stopped: %s", self.path, self.error)
        finally:
            try:
                writer.close()
            except Exception as exc:
                self.error = self.error or f"cannot close: {exc}"
                log.error("%s: cannot close the log: %s", self.path, exc)
