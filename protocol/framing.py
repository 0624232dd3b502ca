"""TCP framing: each message is a 4-byte big-endian length then its msgpack bytes.

`FrameReader` splits a byte stream into frames without trusting the peer: a
length above the maximum is refused before any of it is buffered.
`Connection` wraps a connected socket (blocking, for one reader and any number
of writers) and does the handshake of both roles.

Two kinds of fault, and every end of a link (dock, station) treats them alike:
a `FramingError` (a header above the maximum) leaves the stream out of step for
good, so the link is closed with an Error naming why (`Connection.close(linger)`, so
that the Error is not lost to a reset); a well-framed message that does not decode is
a plain ProtocolError, answered and skipped.
"""

from __future__ import annotations

import hmac
import os
import socket
import struct
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

from protocol.codec import Envelope, decode, encode_body, envelope_head
from protocol.errors import ProtocolError, clip
from protocol.messages import Error, Hello
from protocol.schema import PROTOCOL_VERSION, Message

HEADER = struct.Struct(">I")
DEFAULT_MAX_FRAME = 16 * 1024 * 1024  # bytes
MAX_SEQ = 2**64 - 1  # the largest seq msgpack carries: it has the longest encoding
RECV_BYTES = 1 << 16  # bytes a read asks for at least
DRAIN_BYTES = 1 << 20  # what a closing end reads of a peer's last bytes at most; a peer sending more is reset


def frame(payload: bytes, max_frame: int = DEFAULT_MAX_FRAME) -> bytes:
    """Length prefix + payload; ProtocolError if the payload is too large."""
    if len(payload) > max_frame:
        raise ProtocolError(f"frame of {len(payload)} bytes exceeds the maximum of {max_frame}")
    return HEADER.pack(len(payload)) + payload


class FramingError(ProtocolError):
    """The byte stream cannot be split into frames any more: the link must close (the text says why)."""


class FrameReader:
    """Incremental splitter of a byte stream into frame payloads; it holds at most one frame's bytes.

    A header above the maximum is a FramingError: the reader frees what it held, keeps the fault, and
    refuses everything after it (nothing after a bad header can be trusted to start a frame).
    """

    def __init__(self, max_frame: int = DEFAULT_MAX_FRAME) -> None:
        self.max_frame = max_frame
        self._buffer = bytearray()
        self.fault = ""  # why the stream is out of step, once it is

    def feed(self, data: bytes) -> list[bytes]:
        """Add bytes; return the complete payloads now available, in order.

        Raises FramingError at a header above the maximum, unless frames completed before it
        (those are returned; the next feed raises).
        """
        if self.fault:
            raise FramingError(self.fault)
        self._buffer += data
        out: list[bytes] = []
        while len(self._buffer) >= HEADER.size:
            (length,) = HEADER.unpack_from(self._buffer)
            if length > self.max_frame:
                self.fault = f"peer announced a frame of {length} bytes, maximum is {self.max_frame}"
                self._buffer = bytearray()  # never hold on to what follows
                if not out:
                    raise FramingError(self.fault)
                break
            end = HEADER.size + length
            if len(self._buffer) < end:
                break
            with memoryview(self._buffer) as view:  # one copy of the payload (a slice would copy it twice)
                out.append(view[HEADER.size : end].tobytes())
            del self._buffer[:end]
        return out

    @property
    def missing(self) -> int:
        """Bytes still to come before the frame being received is complete (at least 1; its header's, if that is
        not in yet)."""
        if len(self._buffer) < HEADER.size:
            return HEADER.size - len(self._buffer)
        (length,) = HEADER.unpack_from(self._buffer)
        return max(1, HEADER.size + min(length, self.max_frame) - len(self._buffer))

    @property
    def pending(self) -> int:
        """Bytes received but not yet part of a complete frame."""
        return len(self._buffer)


@dataclass(frozen=True)
class Outgoing:
    """A message encoded once, to go on any number of links: each stamps its own seq when it sends it."""

    type: str
    t: float  # the sender's wall clock (s)
    body: bytes  # msgpack of the message's body (codec.encode_body)

    @classmethod
    def of(cls, msg: Message, t: float = 0.0, max_frame: int = DEFAULT_MAX_FRAME) -> Outgoing:
        """Encode `msg`; ProtocolError if it cannot be encoded or would not fit a frame on any link."""
        body = encode_body(msg)  # first: it checks that `msg` is a message at all
        out = cls(msg.TYPE, t, body)
        head = _longest_head(out.type) if type(t) is float else len(envelope_head(out.type, MAX_SEQ, t))
        size = head + len(out.body)
        if size > max_frame:
            raise ProtocolError(f"frame of {size} bytes exceeds the maximum of {max_frame}")
        return out

    def framed(self, seq: int, max_frame: int = DEFAULT_MAX_FRAME) -> bytes:
        """The frame of this message as sequence number `seq`."""
        return b"".join(self.frame_parts(seq, max_frame))

    def frame_parts(self, seq: int, max_frame: int = DEFAULT_MAX_FRAME) -> tuple[bytes, bytes, bytes]:
        """`framed` in its three pieces (length, envelope head, body), to be joined with others' in one copy."""
        head = envelope_head(self.type, seq, self.t)
        size = len(head) + len(self.body)
        if size > max_frame:
            raise ProtocolError(f"frame of {size} bytes exceeds the maximum of {max_frame}")
        return HEADER.pack(size), head, self.body


@cache
def _longest_head(name: str) -> int:
    """Bytes of the longest envelope head of message type `name` (any float t packs in 9 bytes)."""
    return len(envelope_head(name, MAX_SEQ, 0.0))


def close_draining(sock: socket.socket, linger: float) -> None:
    """Close `sock` so that what was sent last (an Error saying why) reaches the peer.

    Closing on unread bytes makes Linux reset the connection, and a reset destroys what still waits to
    reach the peer. So: stop sending (the peer reads our last bytes, then the end), read and discard
    what the peer still sends until it closes, `linger` s pass (a deadline: a peer trickling bytes
    cannot stretch it) or DRAIN_BYTES came (a peer that floods is reset), then close.
    `linger` 0 closes at once, and wakes a thread blocked reading `sock`.
    """
    deadline = time.monotonic() + linger
    drained = 0
    try:
        sock.shutdown(socket.SHUT_WR if linger > 0 else socket.SHUT_RDWR)
        while drained < DRAIN_BYTES and (remaining := deadline - time.monotonic()) > 0:
            sock.settimeout(remaining)
            data = sock.recv(1 << 16)
            if not data:
                break
            drained += len(data)
    except OSError:  # includes the deadline's timeout, and a peer that is gone already
        pass
    finally:
        sock.close()


IOV_MAX = min(os.sysconf("SC_IOV_MAX"), 1024) if hasattr(os, "sysconf") else 16  # buffers one sendmsg takes


def send_parts(sock: socket.socket, parts: Sequence[bytes]) -> None:
    """`sock.sendall(b"".join(parts))` without the join: the kernel gathers the parts (no copy of a camera image's
    100 kB into one buffer first); what a send leaves unsent is sent next, as sendall does."""
    views = [memoryview(part) for part in parts if part]
    while views:
        sent = sock.sendmsg(views[:IOV_MAX])
        while sent:  # drop what went: whole parts, then the front of the one it stopped in
            size = views[0].nbytes
            if sent < size:
                views[0] = views[0][sent:]
                break
            sent -= size
            del views[0]


class ConnectionClosed(ConnectionError):
    """The peer closed the connection (cleanly or not)."""


class Connection:
    """A framed message link over a connected TCP socket."""

    def __init__(self, sock: socket.socket, max_frame: int = DEFAULT_MAX_FRAME) -> None:
        self.sock = sock
        self.max_frame = max_frame
        self._reader = FrameReader(max_frame)
        self._pending: deque[bytes] = deque()  # frames received, not yet decoded
        self._send_lock = threading.Lock()  # guards the socket's sending side and _seq
        self._seq = 0  # of the next message this end sends: per link, in the order they go on the wire
        try:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        except OSError:
            pass

    @classmethod
    def connect(cls, host: str, port: int, timeout: float = 5.0, max_frame: int = DEFAULT_MAX_FRAME) -> Connection:
        """Open a TCP connection to host:port."""
        sock = socket.create_connection((host, port), timeout=timeout)
        sock.settimeout(None)
        return cls(sock, max_frame)

    def send(self, msg: Message, t: float = 0.0) -> None:
        """Encode, frame and send one message (thread-safe)."""
        self.send_all([Outgoing.of(msg, t, self.max_frame)])

    def send_all(self, messages: Sequence[Outgoing]) -> None:
        """Send messages in order, each stamped with this link's next seq (thread-safe)."""
        with self._send_lock:  # one lock for seq and socket: seqs go on the wire in order, none twice
            seq, most = self._seq, self.max_frame
            parts = [part for i, m in enumerate(messages) for part in m.frame_parts(seq + i, most)]
            self._seq += len(messages)
            send_parts(self.sock, parts)

    def send_raw(self, data: bytes) -> None:
        """Send bytes as they are (thread-safe): frames that carry their own seq, or a test's garbage."""
        with self._send_lock:
            self.sock.sendall(data)

    def receive(self, timeout: float | None = None) -> Envelope:
        """The next message within `timeout` s (None: however long it takes); raises ConnectionClosed,
        TimeoutError, FramingError (close the link) or ProtocolError (that message is malformed; the next
        one may be fine).

        The timeout is a deadline for the whole message, not for each read: a peer trickling a byte at a
        time cannot stretch it (the bytes it sent are kept for the next call).
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self._pending:
            if self._reader.fault:
                raise FramingError(self._reader.fault)
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0:
                raise TimeoutError("no message within the timeout")
            self.sock.settimeout(remaining)
            try:  # the rest of a large frame in one read (a camera image is 100 kB), not in 64 kB pieces
                data = self.sock.recv(max(RECV_BYTES, self._reader.missing))
            except TimeoutError:
                raise TimeoutError("no message within the timeout") from None
            except OSError as exc:
                raise ConnectionClosed(str(exc)) from None
            if not data:
                raise ConnectionClosed("peer closed the connection")
            self._pending.extend(self._reader.feed(data))
        return decode(self._pending.popleft())

    def close(self, linger: float = 0.0) -> None:
        """Close the socket; safe to call twice. `linger` > 0: drain first (`close_draining`), so that the
        last message sent (an Error saying why) is not lost to a reset."""
        close_draining(self.sock, linger)

    # --- handshake -----------------------------------------------------------

    def client_handshake(self, role: str, name: str = "", token: str | None = None, timeout: float = 5.0) -> Message:
        """Send Hello and return the server's answer (e.g. Welcome); ProtocolError if refused."""
        self.send(Hello(PROTOCOL_VERSION, role, name, token))
        reply = self.receive(timeout).message
        if isinstance(reply, Error):
            raise ProtocolError(clip(f"handshake refused: {reply.code}: {reply.text}"))  # the peer's words, cut
        return reply

    def server_handshake(self, token: str | None = None, timeout: float = 5.0) -> Hello:
        """Wait for the peer's Hello and check version and token; answers Error and raises if wrong."""
        try:
            first = self.receive(timeout).message
        except ProtocolError as exc:  # the peer deserves to hear why, like any other refusal
            first, problem = None, (fault_code(exc), str(exc))
        else:
            problem = _refusal(first, token)
        if problem:
            code, text = problem
            try:
                self.send(Error(code, clip(text)))
            except OSError:
                pass
            raise ProtocolError(f"handshake: {clip(text)}")
        return first  # type: ignore[return-value]


def fault_code(exc: ProtocolError) -> str:
    """The Error code that tells a peer what was wrong with what it sent: framing or malformed."""
    return "framing" if isinstance(exc, FramingError) else "malformed"


def _refusal(first: Message, token: str | None) -> tuple[str, str] | None:
    """Why a server refuses `first` as the opening message of a link (code, text), or None if it is fine."""
    if not isinstance(first, Hello):
        return ("handshake", f"expected hello first, got {first.TYPE}")
    if first.protocol_version != PROTOCOL_VERSION:
        return ("version", f"protocol version {first.protocol_version} is not {PROTOCOL_VERSION}")
    if token is not None and not _same_token(first.token, token):
        return ("token", "wrong or missing token")
    return None


def _same_token(given: str | None, expected: str) -> bool:
    """Token check in constant time, so that timing does not reveal how much of a guess was right."""
    return given is not None and hmac.compare_digest(given.encode("utf-8"), expected.encode("utf-8"))
