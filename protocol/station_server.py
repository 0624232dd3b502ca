"""A station server: the TCP link between a program and its stations (the player's Dock, report Sec. 2.2.3,
and the world's station link).

It redirects the stations' messages to its owner's loop (commands, taken once per frame) and
sends the streams to each station that subscribed to them, at most at the rate it asked for. A
slow or vanished station never stalls the loop: each station has a bounded queue, and when it is
full the oldest stream message is dropped and counted (answers are never dropped: see
tcp_server.Outbox).

Nothing a station sends grows the owner's memory without bound or goes unanswered:
at most `max_stations` at once, counted from accept, so a station in its handshake too
(the next is refused with an Error naming the cap; a handshake has `handshake_timeout` s,
so tokenless peers cannot hold the places for long); a framing fault closes that
station's link with an Error naming why, a malformed message is answered and skipped; a
command that does not fit the inbox is answered busy and counted (`refused`). An answer
quotes what the station sent in a few dozen characters (protocol.errors.quote) and its
text is clipped, so answers waiting for a station that does not read stay small.

Envelope time `t` of everything the server sends is its wall clock (Unix s),
so a station can measure latency; message bodies carry simulated time. Each link
numbers what it sends (`seq`) from 0, in the order it goes on the wire.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from protocol.errors import QUOTE_CHARS, ProtocolError, clip, quote
from protocol.framing import DEFAULT_MAX_FRAME, Connection, ConnectionClosed, FramingError, Outgoing
from protocol.messages import EVENT_STREAMS, Command, CommandResult, Error, Subscribe, Welcome
from protocol.schema import PROTOCOL_VERSION, Message
from protocol.tcp_server import REFUSAL_LINGER, CommandServer, Outbox, TcpCommandSource
from protocol.throttle import worth_logging

DEFAULT_MAX_STATIONS = 8  # each costs two threads
QUEUE_LENGTH = 64  # monitor messages per station before the oldest are dropped
RATE_SLACK = 0.9  # fraction of a stream's period that must have passed before the next message
FAREWELL_S = 1.0  # s the writer has to send the Error that closes a link, and the peer to read it
HANDSHAKE_TIMEOUT = 2.0  # s a connection has to send its Hello: it holds a place under the cap meanwhile
MIN_FRAME = 8192  # bytes: the smallest max_frame; it holds any Error we send (TEXT_CHARS of up to 4 bytes each)


def _body_bytes(out: Outgoing) -> int:
    """What an outgoing message weighs in an Outbox."""
    return len(out.body)


@dataclass
class Station:
    """One connected station: its socket, subscriptions and outgoing queue."""

    conn: Connection
    address: str
    name: str = ""
    rates: dict[str, float] = field(default_factory=dict)  # stream -> max Hz
    last_sent: dict[str, float] = field(default_factory=dict)  # stream -> wall time
    outbox: Outbox[Outgoing] = field(default_factory=lambda: Outbox(QUEUE_LENGTH, _body_bytes))
    faults: dict[str, int] = field(default_factory=dict)  # kind -> how many: malformed, unexpected, its own Errors
    log: logging.Logger = logging.getLogger("protocol.station_server")  # the server's

    @property
    def alive(self) -> bool:
        return self.outbox.alive

    def write(self, batch: list[Outgoing]) -> None:
        """Send `batch` now, numbered on this link (the writer's job: see Outbox.run)."""
        self.conn.send_all(batch)

    def close(self, linger: float = 0.0) -> None:
        """Close the link (the server's CommandServer does, once); `linger` > 0: drain what the station sends first."""
        self.conn.close(linger)

    def due(self, stream: str, now: float) -> bool:
        """Whether a message of `stream` should go to this station now (subscription and rate)."""
        rate = self.rates.get(stream, 0.0)
        if rate <= 0:
            return False
        if stream in EVENT_STREAMS:
            return True  # events (log lines, crash reports) are never thinned
        # 10% slack: a stream published at exactly the subscribed rate, with jitter, still gets every message.
        return now - self.last_sent.get(stream, -1e9) >= RATE_SLACK / rate

    def answer(self, msg: Message) -> None:
        """Queue `msg` as an answer (never dropped); ProtocolError if it does not encode or fit this link's frames."""
        self.outbox.answer(Outgoing.of(msg, time.time(), self.conn.max_frame))

    def refuse(self, code: str, text: str) -> None:
        """Answer with Error(code, text), the text clipped: something this station sent is refused."""
        self.answer(Error(code, clip(text)))  # fits: the link's max_frame is at least MIN_FRAME

    def note(self, kind: str, what: str) -> None:
        """Log a fault of this station, `what` clipped: of each kind the 1st, 2nd, 4th, 8th... (log lines go to
        the stations too)."""
        n = self.faults[kind] = self.faults.get(kind, 0) + 1
        if worth_logging(n):
            self.log.warning("station %s %s (%d %s so far)", self.address, clip(what), n, kind)


class StationServer(TcpCommandSource[Station]):
    """TCP server for stations: handshake, stream subscriptions, commands (start, stop, take_commands: its base)."""

    def __init__(
        self,
        *,
        owner: str,
        what: str,
        port: int,
        log: logging.Logger,
        name: str,
        team: int,
        number: int,
        streams: Sequence[str],
        commands: Sequence[str],
        special_actions: Sequence[str] = (),
        host: str = "127.0.0.1",
        token: str | None = None,
        max_frame: int = DEFAULT_MAX_FRAME,
        max_stations: int = DEFAULT_MAX_STATIONS,
        handshake_timeout: float = HANDSHAKE_TIMEOUT,
    ) -> None:
        """`owner` names what serves ("player", "world") in what stations are told, `what` the server in thread
        names and errors ("dock"), `log` where its log lines go; `name`, `team` and `number` go in the Welcome
        (a world has no team: 0); `handshake_timeout`: s a new connection has to send its Hello (it holds a
        place under the cap)."""
        if max_frame < MIN_FRAME:
            raise ValueError(f"max_frame {max_frame} is below {MIN_FRAME} bytes: an Error might not fit")
        super().__init__(
            CommandServer(
                what,
                "station",
                self._serve,
                host=host,
                port=port,
                token=token,
                max_connections=max_stations,
                refusal=self._refusal,
            )
        )
        self.owner, self.log = owner, log
        self.name, self.team, self.number = name, team, number
        self.streams = tuple(streams)
        self.commands = tuple(commands)
        self.special_actions = tuple(special_actions)
        self.host, self.token, self.max_frame = host, token, max_frame
        self.handshake_timeout = handshake_timeout
        self._lock = threading.Lock()  # guards the stations' subscriptions (rates, last_sent)

    # --- used by the owner's loop (the Core, the world) ---------------------------------

    def wants(self, stream: str) -> bool:
        """Whether any station would take a message of `stream` now (saves building it)."""
        return stream in self.wanted((stream,))

    def wanted(self, streams: Iterable[str]) -> frozenset[str]:
        """Those of `streams` some station would take a message of now: one look for a frame's monitors."""
        now = time.monotonic()
        stations = self._server.peers()
        with self._lock:
            return frozenset(s for s in streams if any(st.due(s, now) for st in stations))

    def publish(self, msg: Message) -> None:
        """Send `msg` on its stream to every station due for it; never blocks."""
        self.publish_all((msg,))

    def publish_all(self, messages: Sequence[Message]) -> None:
        """Send each message on its stream to every station due for it, in order: each encoded once, and queued
        for a station in one go (one wake-up of its writer); never blocks."""
        now = time.monotonic()
        stations = self._server.peers()
        targets: list[list[int]] = []  # per message, the stations (indices) due for it
        with self._lock:
            for msg in messages:  # one after the other: a stream's second message in a batch is not due
                due = [i for i, st in enumerate(stations) if st.due(msg.TYPE, now)]
                for i in due:
                    stations[i].last_sent[msg.TYPE] = now
                targets.append(due)
        batches: list[list[Outgoing]] = [[] for _ in stations]
        for msg, due in zip(messages, targets):
            if not due:
                continue
            try:
                out = Outgoing.of(msg, time.time(), self.max_frame)  # encoded once; each link stamps its seq
            except ProtocolError as exc:
                self.log.error("cannot publish %s: %s", msg.TYPE, exc)
                continue
            for i in due:
                batches[i].append(out)
        for st, batch in zip(stations, batches):
            if batch:
                st.outbox.post(*batch)

    def reply(self, station: Station, result: CommandResult) -> None:
        """Answer a command on the station that sent it."""
        if not station.alive:
            return
        try:
            station.answer(result)
        except ProtocolError as exc:  # e.g. a value that is not plain data, or too big: say so instead of failing
            station.answer(CommandResult(result.id, False, clip(f"result cannot be sent: {exc}")))

    @property
    def max_stations(self) -> int:
        """How many stations the server serves at once."""
        return self._server.max_connections

    @property
    def station_count(self) -> int:
        """Stations served now, those still in their handshake too: what the cap counts (below it, the next gets in)."""
        return self._server.connections

    @property
    def dropped(self) -> int:
        """Messages dropped because a station was slow, over the server's life."""
        return self._server.dropped

    # --- threads -----------------------------------------------------------------

    def _refusal(self) -> bytes:
        """What a station beyond the cap receives (it has not shaken hands: its first message is this Error)."""
        n = self.max_stations
        stations = f"{n} station{'s' if n != 1 else ''}"
        text = f"the {self.owner} takes at most {stations} at once (--max-stations); try again later"
        return Outgoing.of(Error("full", text), time.time(), self.max_frame).framed(0, self.max_frame)

    def _serve(self, sock: socket.socket, address: str) -> None:
        conn = Connection(sock, self.max_frame)
        try:
            hello = conn.server_handshake(self.token, timeout=self.handshake_timeout)
            welcome = Welcome(
                PROTOCOL_VERSION, self.name, self.team, self.number, self.streams, self.commands, self.special_actions
            )
            conn.send(welcome)
        except (ProtocolError, ConnectionClosed, TimeoutError, OSError) as exc:
            self.log.warning("station %s refused: %s", address, exc)
            # A refused Hello was answered with an Error: as a station refused for the cap, it gets the time to read it.
            conn.close(REFUSAL_LINGER if isinstance(exc, ProtocolError) else 0.0)
            return
        station = Station(conn, address, clip(hello.name, QUOTE_CHARS), log=self.log)
        self._server.add(station)
        self.log.info("station %s (%s) connected", address, quote(hello.name) if hello.name else "unnamed")
        try:
            self._read_loop(station)
        finally:
            # The reader closes, draining: whatever it last answered gets to the station.
            self._server.drop(station, FAREWELL_S)
            self.log.info("station %s disconnected", address)

    def _read_loop(self, st: Station) -> None:
        # Before each read: room for its answer, so a station that does not read them stops being read.
        while self._server.running and st.outbox.wait_for_room():
            try:
                msg = st.conn.receive().message
            except FramingError as exc:
                # The stream is out of step for good: say why, then close (memory stays bounded by the reader).
                self.log.warning("station %s: %s; closing its link", st.address, exc)
                st.refuse("framing", f"{exc}; closing the link")
                st.outbox.flush(FAREWELL_S)  # then the drop drains what the station sends: no reset destroys it
                return
            except ProtocolError as exc:
                # A well-framed message that does not decode is answered and skipped; the link stays up.
                st.refuse("malformed", str(exc))
                st.note("malformed", f"sent a malformed message: {exc}")
                continue
            except (ConnectionClosed, OSError):
                return
            if isinstance(msg, Subscribe):
                unknown = sorted(set(msg.streams) - set(self.streams))
                with self._lock:
                    for stream, rate in msg.streams.items():
                        if stream in self.streams:
                            st.rates[stream] = rate
                if unknown:
                    st.refuse("unknown_stream", f"no such stream: {quote(unknown)}")
            elif isinstance(msg, Command):
                busy = self._server.inbox.offer(st, msg)
                if busy is not None:
                    self.reply(st, busy)
            elif isinstance(msg, Error):  # the station refused something we sent: say so, never answer an answer
                st.note("errors", f"refused something: {clip(msg.code, QUOTE_CHARS)}: {msg.text}")
            else:
                st.refuse("unexpected", f"a {self.owner} does not take {msg.TYPE}")
                st.note("unexpected", f"sent {msg.TYPE}, which a {self.owner} does not take")
