"""Reading a log (the format: protocol.log_format).

`LogReader` indexes a log without decompressing it (chunk headers and MCAP message
indexes), so opening and seeking a ten-minute log are fast. It reads what can be
read: a file whose writer was killed (no footer, a partial record at the end) up to
its last whole chunk, and a damaged chunk is skipped with a warning that names the
file and the byte offset.
"""

from __future__ import annotations

import collections
import logging
import os
import struct
import threading
import zlib
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import zstandard

from protocol.codec import decode
from protocol.errors import ProtocolError
from protocol.log_format import NS, LogError
from protocol.schema import Message

log = logging.getLogger("protocol.log_reader")

MAGIC = b"\x89MCAP0\r\n"
CHUNK_CACHE = 8  # decompressed chunks a reader keeps (about 3 MB each)

# MCAP opcodes (https://mcap.dev/spec).
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _MESSAGE_INDEX = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07
_DATA_END = 0x0F
_KNOWN_OPCODES = frozenset(range(0x01, 0x10))
_RECORD_HEAD = struct.Struct("<BQ")  # opcode, length
_CHUNK_HEAD = struct.Struct("<QQQII")  # start time, end time, uncompressed size, crc, compression length
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_CHANNEL_HEAD = struct.Struct("<HHI")  # id, schema id, topic length

#: What a reader prefers as its frame timeline, first present wins.
FRAME_CHANNELS = ("camera_image", "sensor_frame")


class _DamagedChunk(LogError):
    """A chunk of a log cannot be read (already warned about)."""


@dataclass(frozen=True)
class LoggedMessage:
    """One message read from a log: log time (s), frame number, wall time (Unix s) and the message."""

    time: float
    frame: int
    wall: float
    message: Message


@dataclass
class _Chunk:
    """Where a chunk lies in the file and what it holds."""

    offset: int  # file offset of the chunk record
    data_offset: int  # file offset of its (compressed) records
    data_length: int
    compression: str
    uncompressed_size: int
    crc: int
    indexed: bool = False  # message indexes were found after it
    damaged: str = ""  # why it cannot be read, once found out


@dataclass(frozen=True)
class ChannelInfo:
    """One channel of a log: its message type, how many messages it has, and their first and last log time (s)."""

    type: str
    count: int
    start: float
    end: float


class LogReader:
    """Random access to one log, in log-time order: `len()`, `[i]`, `times`, `frames`, `state_at()`.

    Thread-safe (a replay thread and GUI callbacks share one reader). Damage is
    reported in `warnings` (and logged), never raised, once the file is open.
    """

    def __init__(self, path: str | Path, cache_chunks: int = CHUNK_CACHE) -> None:
        """Open and index `path`; LogError if it is not a log at all (missing, empty, not MCAP)."""
        self.path = Path(path)
        try:
            self._file = open(self.path, "rb")
        except OSError as exc:
            raise LogError(f"cannot open log {self.path}: {exc.strerror or exc}") from None
        self.size = os.fstat(self._file.fileno()).st_size
        self.warnings: list[str] = []
        self.complete = False  # the writer closed the file (footer present)
        self._lock = threading.RLock()
        self._chunks: list[_Chunk] = []
        self._channels: dict[int, str] = {}
        self._cache: collections.OrderedDict[int, bytes] = collections.OrderedDict()
        self._cache_chunks = cache_chunks
        self._undecodable: set[str] = set()
        try:
            entries = self._scan()
            self._build(entries)
        except BaseException:
            self._file.close()
            raise

    # --- what is in it ---------------------------------------------------------------

    def __len__(self) -> int:
        return len(self._time)

    @property
    def times(self) -> np.ndarray:
        """Log time (s) of every message, in order (read-only)."""
        return self._seconds

    @property
    def start(self) -> float:
        """Log time (s) of the first message (0 for an empty log)."""
        return float(self._seconds[0]) if len(self) else 0.0

    @property
    def end(self) -> float:
        """Log time (s) of the last message (0 for an empty log)."""
        return float(self._seconds[-1]) if len(self) else 0.0

    @property
    def duration(self) -> float:
        """Seconds of log time from the first message to the last."""
        return self.end - self.start

    @property
    def types(self) -> tuple[str, ...]:
        """The message types in the log, by name."""
        return tuple(sorted(self._by_type))

    def channels(self) -> list[ChannelInfo]:
        """Every channel with its message count and time span, by type name."""
        out = []
        for name in self.types:
            positions = self._by_type[name]
            first, last = float(self._seconds[positions[0]]), float(self._seconds[positions[-1]])
            out.append(ChannelInfo(name, len(positions), first, last))
        return out

    def positions(self, message_type: str) -> np.ndarray:
        """Indices (into this reader) of the messages of one type, in order; empty if none."""
        return self._by_type.get(message_type, np.zeros(0, np.int64))

    @property
    def frame_type(self) -> str | None:
        """The message type whose messages make the frame timeline (camera_image if recorded), or None."""
        return self._frame_type

    @property
    def frames(self) -> np.ndarray:
        """Indices of the frame timeline's messages (one per camera frame); every message if no frame type."""
        return self._frames

    @property
    def chunk_offsets(self) -> list[int]:
        """Byte offset of every chunk found, in file order (where a warning about a chunk points)."""
        return [c.offset for c in self._chunks]

    def frame_number(self, i: int) -> int:
        """The camera frame number of message `i` (MCAP sequence; no decoding)."""
        return self._record_header(i)[1]

    # --- reading ---------------------------------------------------------------------

    def __getitem__(self, i: int) -> LoggedMessage:
        """Message `i`; LogError if its chunk is damaged or it cannot be decoded."""
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"message {i} of a log with {n}")
        i %= n
        with self._lock:
            data, off = self._chunk_data(int(self._chunk[i])), int(self._offset[i])
            _, length = _RECORD_HEAD.unpack_from(data, off)
            _, sequence, log_time, publish = _MESSAGE_HEAD.unpack_from(data, off + 9)
            payload = data[off + 9 + _MESSAGE_HEAD.size : off + 9 + length]
        try:
            envelope = decode(payload)
        except ProtocolError as exc:
            where = f"{self.path}: message {i} (log time {log_time / NS:.3f} s)"
            raise LogError(f"{where} cannot be decoded: {exc}") from None
        return LoggedMessage(log_time / NS, sequence, publish / NS, envelope.message)

    def get(self, i: int) -> LoggedMessage | None:
        """Message `i`, or None (with a warning, once per damaged chunk or undecodable type) if it cannot be read."""
        try:
            return self[i]
        except _DamagedChunk:
            return None  # warned when the damage was found
        except LogError as exc:
            channel = self._channels.get(int(self._channel[i % len(self)]), "?")
            if channel not in self._undecodable:
                self._undecodable.add(channel)
                self._warn(f"{exc} (further {channel} messages that cannot be decoded are skipped silently)")
            return None

    def read(self, start: int = 0, stop: int | None = None) -> Iterator[LoggedMessage]:
        """Messages start..stop-1 in order, skipping (with a warning) any that cannot be read."""
        for i in range(max(start, 0), len(self) if stop is None else min(stop, len(self))):
            item = self.get(i)
            if item is not None:
                yield item

    def __iter__(self) -> Iterator[LoggedMessage]:
        return self.read()

    def index_after(self, t: float) -> int:
        """Index of the first message with log time > t (s): messages before it are the past at t."""
        return int(np.searchsorted(self._time, round(t * NS), side="right"))

    def state_at(self, i: int, exclude: Collection[str] = ()) -> list[int]:
        """Indices of the newest message of each type before index `i` (what the monitors show at `i`), in order;
        types in `exclude` left out."""
        out = []
        for name, positions in self._by_type.items():
            if name in exclude:
                continue
            k = int(np.searchsorted(positions, i, side="left"))
            if k > 0:
                out.append(int(positions[k - 1]))
        return sorted(out)

    def find_frame(self, number: int) -> int | None:
        """Position in `frames` of camera frame `number` (or the first after it), None if past the end.

        Frame numbers grow with log time (one a camera frame), so an interpolation search finds
        it in a few probes, each decompressing at most one chunk; every other probe halves the
        interval, so uneven numbers (dropped frames, a restarted player) cost at most twice a
        binary search.
        """
        frames, number_at = self._frames, self.frame_number
        if not len(frames):
            return None
        lo, hi = 0, len(frames) - 1
        f_lo, f_hi = number_at(int(frames[lo])), number_at(int(frames[hi]))
        if number <= f_lo:
            return 0
        if number > f_hi:
            return None
        halve = False
        while hi - lo > 1:  # frame at lo < number <= frame at hi
            if halve or f_hi <= f_lo:
                mid = (lo + hi) // 2
            else:
                mid = min(max(lo + (number - f_lo) * (hi - lo) // (f_hi - f_lo), lo + 1), hi - 1)
            f_mid = number_at(int(frames[mid]))
            if f_mid < number:
                lo, f_lo = mid, f_mid
            else:
                hi, f_hi = mid, f_mid
                if number_at(int(frames[mid - 1])) < number:
                    return mid  # found (the frame before is in the same chunk, nearly always)
            halve = not halve
        return hi

    def close(self) -> None:
        """Close the file."""
        with self._lock:
            self._file.close()
            self._cache.clear()

    def __enter__(self) -> LogReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- indexing --------------------------------------------------------------------

    def _warn(self, text: str) -> None:
        self.warnings.append(text)
        log.warning("%s", text)

    def _scan(self) -> list[tuple[int, int, np.ndarray, np.ndarray]]:
        """Walk the records: chunk positions, message indexes and channels, stopping at the first damage.

        Returns (chunk number, channel id, log times, offsets) per message index found.
        """
        f = self._file
        if self.size < len(MAGIC) or f.read(len(MAGIC)) != MAGIC:
            raise LogError(f"{self.path}: not an MCAP log (no MCAP magic at its start; {self.size} bytes)")
        entries: list[tuple[int, int, np.ndarray, np.ndarray]] = []
        pos = len(MAGIC)
        data_ended = False
        while pos < self.size:
            head = f.read(_RECORD_HEAD.size)
            if len(head) < _RECORD_HEAD.size:
                self._warn(f"{self.path}: ends in a partial record at byte offset {pos} (the writer was stopped?)")
                break
            opcode, length = _RECORD_HEAD.unpack(head)
            end = pos + _RECORD_HEAD.size + length
            if opcode not in _KNOWN_OPCODES:
                self._warn(f"{self.path}: damaged record (opcode 0x{opcode:02x}) at byte offset {pos}; read up to it")
                break
            if end > self.size:
                self._warn(
                    f"{self.path}: ends in a partial record at byte offset {pos} "
                    f"({end - self.size} bytes missing; the writer was stopped?); read up to it"
                )
                break
            if opcode == _CHUNK and not data_ended:
                chunk = self._read_chunk_head(pos, length)
                if chunk is None:
                    break
                self._chunks.append(chunk)
            elif opcode == _MESSAGE_INDEX and self._chunks and not data_ended:
                body = f.read(length)
                channel, n = struct.unpack_from("<HI", body)
                if n % 16 or 6 + n > length:
                    self._warn(f"{self.path}: damaged message index at byte offset {pos}; read up to it")
                    break
                pairs = np.frombuffer(body, "<u8", n // 8, 6).reshape(-1, 2)
                times, offsets = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
                entries.append((len(self._chunks) - 1, channel, times, offsets))
                self._chunks[-1].indexed = True
            elif opcode == _CHANNEL:  # in the summary: the names of every channel, without decompressing
                self._parse_channel(f.read(length))
            elif opcode == _MESSAGE:
                self._warn(f"{self.path}: a message outside any chunk at byte offset {pos} is not read")
            elif opcode == _DATA_END:
                data_ended = True
            elif opcode == _FOOTER:
                self.complete = True
                break
            pos = end
            f.seek(pos)
        return entries

    def _read_chunk_head(self, pos: int, length: int) -> _Chunk | None:
        f = self._file
        head = f.read(_CHUNK_HEAD.size)
        fixed = _CHUNK_HEAD.size + 8
        if len(head) < _CHUNK_HEAD.size or length < fixed:
            self._warn(f"{self.path}: damaged chunk header at byte offset {pos}; read up to it")
            return None
        _, _, size, crc, clen = _CHUNK_HEAD.unpack(head)
        if fixed + clen > length:
            self._warn(f"{self.path}: damaged chunk header at byte offset {pos}; read up to it")
            return None
        compression = f.read(clen).decode("utf-8", "replace")
        (data_length,) = struct.unpack("<Q", f.read(8))
        if fixed + clen + data_length != length or compression not in ("", "zstd"):
            self._warn(f"{self.path}: damaged chunk header at byte offset {pos}; read up to it")
            return None
        return _Chunk(pos, pos + _RECORD_HEAD.size + fixed + clen, data_length, compression, size, crc)

    def _parse_channel(self, body: bytes) -> None:
        try:
            cid, _, tlen = _CHANNEL_HEAD.unpack_from(body)
            topic = body[_CHANNEL_HEAD.size : _CHANNEL_HEAD.size + tlen].decode("utf-8")
        except (struct.error, UnicodeDecodeError):
            return
        self._channels[cid] = topic

    def _chunk_records(self, number: int) -> list[tuple[int, int, int]]:
        """(offset, channel, log time) of each message in a chunk, noting its channels (decompresses it)."""
        data = self._chunk_data(number)
        out, pos = [], 0
        while pos + _RECORD_HEAD.size <= len(data):
            opcode, length = _RECORD_HEAD.unpack_from(data, pos)
            body = pos + _RECORD_HEAD.size
            if body + length > len(data):
                break
            if opcode == _MESSAGE and length >= _MESSAGE_HEAD.size:
                channel, _, log_time, _ = _MESSAGE_HEAD.unpack_from(data, body)
                out.append((pos, channel, log_time))
            elif opcode == _CHANNEL:
                self._parse_channel(data[body : body + length])
            pos = body + length
        return out

    def _build(self, entries: list[tuple[int, int, np.ndarray, np.ndarray]]) -> None:
        """The index arrays, from the message indexes; chunks without (or with doubtful) indexes are read instead."""
        doubtful = {i for i, c in enumerate(self._chunks) if not c.indexed}
        if not self.complete and self._chunks:
            doubtful.add(len(self._chunks) - 1)  # its indexes may have been cut short by the kill
        chunk: list[np.ndarray] = [np.zeros(0, np.int32)]
        channel: list[np.ndarray] = [np.zeros(0, np.int32)]
        times: list[np.ndarray] = [np.zeros(0, np.int64)]
        offsets: list[np.ndarray] = [np.zeros(0, np.int64)]
        for number, cid, t, off in entries:
            if number not in doubtful:
                chunk.append(np.full(len(t), number, np.int32))
                channel.append(np.full(len(t), cid, np.int32))
                times.append(t)
                offsets.append(off)
        for number in sorted(doubtful):
            try:
                records = np.asarray(self._chunk_records(number), np.int64).reshape(-1, 3)
            except LogError:
                continue  # damaged: warned
            chunk.append(np.full(len(records), number, np.int32))
            offsets.append(records[:, 0])
            channel.append(records[:, 1].astype(np.int32))
            times.append(records[:, 2])
        all_chunk, all_channel = np.concatenate(chunk), np.concatenate(channel)
        all_time, all_offset = np.concatenate(times), np.concatenate(offsets)
        order = np.lexsort((all_offset, all_chunk, all_time))  # log time, then file order
        self._chunk, self._channel = all_chunk[order], all_channel[order]
        self._time, self._offset = all_time[order], all_offset[order]
        self._seconds = self._time / NS
        self._seconds.flags.writeable = False
        self._by_type: dict[str, np.ndarray] = {}
        for cid in np.unique(self._channel):
            positions = np.flatnonzero(self._channel == cid)
            name = self._channel_name(int(cid), positions)
            old = self._by_type.get(name)
            self._by_type[name] = positions if old is None else np.union1d(old, positions)
        self._frame_type = next((name for name in FRAME_CHANNELS if name in self._by_type), None)
        self._frames = self._by_type[self._frame_type] if self._frame_type else np.arange(len(self), dtype=np.int64)

    def _channel_name(self, cid: int, positions: np.ndarray) -> str:
        """A channel's type name: from the summary, else the chunk with its first message, else a message itself."""
        if not self._channels.get(cid):
            for number in range(int(self._chunk[positions[0]]) + 1):
                try:
                    self._chunk_records(number)
                except LogError:
                    continue
                if self._channels.get(cid):
                    break
        if not self._channels.get(cid):  # its channel record was in a damaged chunk: a message says its type
            for i in positions[:8]:
                item = self.get(int(i))
                if item is not None:
                    self._channels[cid] = item.message.TYPE
                    break
        return self._channels.get(cid) or f"channel {cid}"

    def _chunk_data(self, number: int) -> bytes:
        """The decompressed records of chunk `number` (cached); LogError naming the offset if it is damaged."""
        with self._lock:
            data = self._cache.get(number)
            if data is not None:
                self._cache.move_to_end(number)
                return data
            chunk = self._chunks[number]
            if chunk.damaged:
                raise _DamagedChunk(chunk.damaged)
            self._file.seek(chunk.data_offset)
            raw = self._file.read(chunk.data_length)
            try:
                data = zstandard.decompress(raw, max_output_size=chunk.uncompressed_size) if chunk.compression else raw
                problem = ""
                if len(data) != chunk.uncompressed_size:
                    problem = f"{len(data)} bytes where {chunk.uncompressed_size} were written"
                elif chunk.crc and zlib.crc32(data) != chunk.crc:
                    problem = "its checksum does not match"
            except zstandard.ZstdError as exc:
                problem = f"it does not decompress ({exc})"
            if problem:
                chunk.damaged = (
                    f"{self.path}: chunk at byte offset {chunk.offset} is damaged: {problem}; its messages are skipped"
                )
                self._warn(chunk.damaged)
                raise _DamagedChunk(chunk.damaged)
            self._cache[number] = data
            while len(self._cache) > self._cache_chunks:
                self._cache.popitem(last=False)
            return data

    def _record_header(self, i: int) -> tuple[int, int, int, int]:
        with self._lock:
            data = self._chunk_data(int(self._chunk[i]))
            return _MESSAGE_HEAD.unpack_from(data, int(self._offset[i]) + _RECORD_HEAD.size)

    def verify(self) -> int:
        """Decompress and check every chunk (warnings name any damage); the number of damaged chunks."""
        bad = 0
        for number in range(len(self._chunks)):
            try:
                self._chunk_data(number)
            except LogError:
                bad += 1
        return bad


def open_log(path: str | Path) -> LogReader:
    """A LogReader on `path` (LogError if it is not a log)."""
    return LogReader(path)
