"""Writing a log (the format: protocol.log_format), in the caller's thread.

`LogWriter` stamps each message with its log time and frame (`Stamper`, by the format's
rules), encodes it as the wire does and adds it to the MCAP file. It closes a zstd chunk
when `CHUNK_BYTES` of messages have gathered or `CHUNK_SECONDS` after the chunk's first
message, whichever comes first, and hands it to the OS at once: a writer killed with
SIGKILL loses at most the last second. A loop that must never wait on a disk puts a
thread and a queue in front of it (player.recorder).

`create_log_file` opens a new file named by the time, never an existing one.
"""

from __future__ import annotations

import collections
import math
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import IO

from mcap.writer import CompressionType, IndexType, Writer

from protocol.codec import encode
from protocol.log_format import ENCODING, MAX_FRAME_SEQUENCE, NS, PROFILE, SUFFIX, LogError
from protocol.schema import PROTOCOL_VERSION, Message

CHUNK_BYTES = 1024 * 1024  # uncompressed bytes: about 10 raw camera frames, what a seek decompresses
CHUNK_SECONDS = 1.0  # s of wall time: the most a killed writer loses
BACKWARDS_RESTART = 1.0  # s: a clock that jumps back further than this has restarted


def log_file_name(when: datetime | None = None) -> str:
    """The file name for a log started at `when` (local time, now by default)."""
    return (when or datetime.now()).strftime("%Y-%m-%dT%H-%M-%S") + SUFFIX


def create_log_file(directory: str | Path, when: datetime | None = None) -> tuple[Path, IO[bytes]]:
    """A new file in `directory` named by the time, opened for writing; never an existing file (a suffix is added)."""
    folder = Path(directory)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LogError(f"cannot create the log directory {folder}: {exc.strerror or exc}") from None
    stem = log_file_name(when).removesuffix(SUFFIX)
    for n in range(10_000):
        path = folder / (f"{stem}{SUFFIX}" if n == 0 else f"{stem}-{n}{SUFFIX}")
        try:
            return path, open(path, "xb")  # exclusive: a file another writer just created is not taken over
        except FileExistsError:
            continue
        except OSError as exc:
            raise LogError(f"cannot create log {path}: {exc.strerror or exc}") from None
    raise LogError(f"{folder}: 10,000 logs named {stem}: choose another directory")


class Stamper:
    """Log time and frame of each message, by the format's rules (protocol.log_format; one per log, one thread)."""

    def __init__(self) -> None:
        self.clock = 0.0  # s, the latest message time seen
        self.frame = 0  # the latest frame number seen
        self._offset = 0  # ns added after a clock restart
        self._last = 0  # ns, the latest log time given

    def stamp(self, msg: Message) -> tuple[int, int]:
        """(log time in ns, frame number) of `msg`."""
        t = getattr(msg, "time", None)
        if isinstance(t, (int, float)) and not isinstance(t, bool) and math.isfinite(t):
            self.clock = float(t)
        frame = getattr(msg, "frame", None)
        if isinstance(frame, int) and not isinstance(frame, bool):
            self.frame = min(max(frame, 0), MAX_FRAME_SEQUENCE)
        ns = round(self.clock * NS) + self._offset
        if ns < self._last - BACKWARDS_RESTART * NS:
            self._offset += self._last - ns  # a restarted clock: go on from where the log is
            ns = self._last
        ns = max(ns, self._last, 0)
        self._last = ns
        return ns, self.frame


@dataclass(frozen=True)
class Encoded:
    """One message ready for the file: its type, wire bytes, log time (ns), frame and wall time (ns)."""

    type: str
    data: bytes
    log_time: int
    frame: int
    wall_time: int


class LogWriter:
    """Writes messages to one new MCAP log (in the caller's thread; player.recorder adds a thread and a queue).

    `chunk_bytes` and `chunk_seconds` bound what a killed writer loses (module docstring).
    """

    def __init__(
        self,
        file: str | Path | IO[bytes],
        *,
        chunk_bytes: int = CHUNK_BYTES,
        chunk_seconds: float = CHUNK_SECONDS,
        metadata: dict[str, str] | None = None,
    ) -> None:
        """`file`: a path (created; an existing file is an error: logs are never overwritten) or an open binary file."""
        if isinstance(file, (str, Path)):
            self.path = Path(file)
            try:
                self._file: IO[bytes] = open(self.path, "xb")
            except FileExistsError:
                raise LogError(f"{self.path} exists: logs are never overwritten") from None
            except OSError as exc:
                raise LogError(f"cannot create log {self.path}: {exc.strerror or exc}") from None
        else:
            self._file = file
            self.path = Path(getattr(file, "name", "<stream>"))
        self.chunk_bytes = chunk_bytes
        self.chunk_seconds = chunk_seconds
        # Chunks are closed here (by size and age), not by the mcap Writer: its size limit is out of reach.
        self._writer = Writer(
            self._file, chunk_size=2**62, compression=CompressionType.ZSTD, index_types=IndexType.ALL
        )
        self._writer.start(profile=PROFILE, library=f"cerberus protocol {PROTOCOL_VERSION}")
        if metadata:
            self._writer.add_metadata("cerberus", {str(k): str(v) for k, v in metadata.items()})
        self._channels: dict[str, int] = {}
        self._stamper = Stamper()
        self._seq = 0
        self._pending_bytes = 0  # uncompressed bytes in the open chunk
        self._chunk_started: float | None = None  # monotonic time of the open chunk's first message
        self.counts: collections.Counter[str] = collections.Counter()
        self.closed = False

    def encode(self, msg: Message, wall_time: float | None = None) -> Encoded:
        """`msg` stamped and encoded (ProtocolError if it cannot be encoded); cheap, in the caller's thread."""
        wall = time.time() if wall_time is None else wall_time
        log_time, frame = self._stamper.stamp(msg)
        self._seq += 1
        return Encoded(msg.TYPE, encode(msg, self._seq, wall), log_time, frame, round(wall * NS))

    def write(self, msg: Message, wall_time: float | None = None) -> None:
        """Stamp, encode and write one message (wall_time: Unix s, now by default)."""
        self.write_encoded(self.encode(msg, wall_time))

    def write_encoded(self, item: Encoded) -> None:
        """Write a message encoded by `encode()`; closes the chunk when it is full or old enough."""
        if self.closed:
            raise LogError(f"{self.path}: log already closed")
        channel = self._channels.get(item.type)
        if channel is None:
            channel = self._writer.register_channel(item.type, ENCODING, 0, {"protocol_version": str(PROTOCOL_VERSION)})
            self._channels[item.type] = channel
        self._writer.add_message(channel, item.log_time, item.data, item.wall_time, item.frame)
        self.counts[item.type] += 1
        self._pending_bytes += len(item.data) + 31  # + the record's own header
        if self._chunk_started is None:
            self._chunk_started = time.monotonic()
        self.tick()

    def tick(self) -> None:
        """Close the open chunk if it is full or older than `chunk_seconds` (call when idle, too)."""
        if self._chunk_started is None:
            return
        if self._pending_bytes >= self.chunk_bytes or time.monotonic() - self._chunk_started >= self.chunk_seconds:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and hand everything to the OS (it survives this process being killed)."""
        self._writer.flush()
        self._pending_bytes = 0
        self._chunk_started = None

    def close(self) -> None:
        """Write the summary and footer and close the file; safe to call twice."""
        if self.closed:
            return
        self.closed = True
        try:
            self._writer.finish()
        finally:
            self._file.close()

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
