"""The Communication object (report Sec. 2.2.2): game data from the GameController and robot-robot messages.

Three UDP flows, all on background threads so that the Core only ever reads snapshots:

- control packets ("RGme", v18) in, on `gc_port`: the game state, kept as a `GameState`;
- return packets ("RGrt", v4) out, every `return_interval` s to the GameController that was last heard, at
  its `gc_return_port`, for as long as control packets keep coming;
- team messages (protocol.teammessage, at most 128 bytes) both ways, broadcast on `team_port`.

Nothing that arrives can stop it: every datagram is checked, anything wrong is counted by reason and logged
(the first time, then every 100th time per reason), and the thread goes on.

Several players on one machine. Team messages are broadcast: every socket bound to the broadcast address
and port with SO_REUSEADDR gets a copy (unicast would reach only one of them). On Linux loopback that is
127.255.255.255, the default, which is also safe: only local processes can send to it. In a real game pass
the subnet's broadcast address (or 255.255.255.255). A GameController broadcasting on loopback reaches
several players only if they bind `gc_host="127.255.255.255"`; a unicast one reaches one player per port.
"""

from __future__ import annotations

import dataclasses
import logging
import selectors
import socket
import threading
import time
from collections import Counter
from collections.abc import Callable

from protocol.errors import ProtocolError
from protocol.gamecontroller import (
    COLOURS,
    CONTROL_HEADER,
    CONTROL_PORT,
    CONTROL_VERSION,
    MAX_PLAYERS,
    NO_TEAM,
    PENALTIES,
    RETURN_PORT,
    SET_PLAYS,
    STATES,
    TEAM_PORT_BASE,
    ControlPacket,
    ReturnPacket,
    pack_return,
    unpack_control,
)
from protocol.messages import GameState
from protocol.teammessage import MAX_SIZE, TeamMessage, pack_team_message, unpack_team_message

__all__ = ["LOOPBACK_BROADCAST", "Communication", "Counters"]

LOOPBACK_BROADCAST = "127.255.255.255"
#: Read buffer: the largest UDP payload, so that an oversized datagram is seen whole (and refused by its
#: length) instead of being cut to a plausible 118 bytes.
MAX_DATAGRAM = 65535
#: Log a repeated problem the first time and then every LOG_EVERY-th time.
LOG_EVERY = 100

Log = Callable[[str, str], None]
"""log(level, text): level is DEBUG, INFO, WARNING or ERROR (as in protocol.messages.TextLog)."""
Address = tuple[str, int]
Handler = Callable[[bytes, Address], None]


@dataclasses.dataclass(frozen=True)
class Counters:
    """What went through a Communication object so far."""

    accepted: int  # control packets accepted
    rejected: dict[str, int]  # incoming datagrams refused, by reason: "gc_..." control, "team_..." team, else ours
    team_in: int  # team messages accepted from team mates
    team_out: int  # team messages sent
    returns_sent: int  # return packets sent
    send_errors: dict[str, int]  # outgoing packets not sent, by reason


def _stdlib_log(level: str, text: str) -> None:
    logging.getLogger(__name__).log(logging.getLevelName(level), text)


def _control_fault(data: bytes) -> str:
    """Why unpack_control refused `data`, as a counter name."""
    if data[:4] != CONTROL_HEADER:
        return "gc_header"
    if len(data) > 4 and data[4] != CONTROL_VERSION:
        return "gc_version"
    return "gc_length"


def _bound_udp(host: str, port: int) -> socket.socket:
    """A non-blocking UDP socket bound to host:port that other players on this machine may share."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # shared port: broadcasts reach everyone
        sock.bind((host, port))
        sock.setblocking(False)
    except OSError:
        sock.close()
        raise
    return sock


class Communication:
    """UDP: GameController control packets in, return packets out, team messages both ways.

    `start()` binds the sockets and starts the threads; `stop()` ends them. Everything else is thread-safe
    and never blocks on the network. Times (team_mates(), last_packet_age, gc_timeout) are seconds of
    `clock`: the wall clock by default, the player's simulated time in a player (cerberus-player passes it),
    so that a run faster than real time ages packets as the game does.
    """

    def __init__(
        self,
        team: int,
        number: int,
        *,
        gc_host: str = "127.0.0.1",
        gc_port: int = CONTROL_PORT,
        gc_return_port: int = RETURN_PORT,
        team_port: int | None = None,
        team_host: str = LOOPBACK_BROADCAST,
        team_bind: str | None = None,
        return_interval: float = 0.5,
        gc_timeout: float = 5.0,
        default_state: str = "INITIAL",
        log: Log | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        """Team 0-254 and player number 1-20 as the GameController knows them.

        gc_host, gc_port: where control packets are heard (0.0.0.0 in a real game; port 0 picks a free one).
        gc_return_port: the GameController's port for return packets, at the address control packets came from.
        team_port: team messages' port, 10000 + team unless given. team_host: where team messages are sent
        (a broadcast address); team_bind: where they are heard, team_host unless given.
        return_interval: s of wall time between return packets; gc_timeout: s (of `clock`) without a control
        packet after which return packets stop. default_state: the game state until a control packet arrives.
        clock: s, what packets are timed by (called from the threads too); the wall clock unless given.
        """
        if not 0 <= team < NO_TEAM:
            raise ValueError(f"team {team} is outside 0..{NO_TEAM - 1}")
        if not 1 <= number <= MAX_PLAYERS:
            raise ValueError(f"player number {number} is outside 1..{MAX_PLAYERS}")
        if default_state not in STATES:
            raise ValueError(f"default_state {default_state!r} is not one of {', '.join(STATES)}")
        if not return_interval > 0 or not gc_timeout > 0:
            raise ValueError("return_interval and gc_timeout must be positive")
        self.team = team
        self.number = number
        self.gc_host = gc_host
        self.gc_port = gc_port
        self.gc_return_port = gc_return_port
        self.team_port = TEAM_PORT_BASE + team if team_port is None else team_port
        self.team_host = team_host
        self.team_bind = team_host if team_bind is None else team_bind
        self.return_interval = return_interval
        self.gc_timeout = gc_timeout
        self._log_fn: Log = log or _stdlib_log
        self._clock = clock

        self._lock = threading.Lock()  # guards everything below that the threads share
        self._game = GameState(state=default_state, team=team)
        self._message_budget: int | None = None  # the last control packet's
        #: Team messages our team may still send as we reckon it (budget_left); None before a packet
        self._budget_left: int | None = None
        self._budget_half: bool | None = None  # the half (first_half) the reckoning is of
        self._last_packet: float | None = None
        self._gc_address: Address | None = None
        self._report = ReturnPacket(number, team)
        self._mates: dict[int, tuple[float, TeamMessage]] = {}
        self._accepted = 0
        self._team_in = 0
        self._team_out = 0
        self._returns_sent = 0
        self._rejected: Counter[str] = Counter()
        self._send_errors: Counter[str] = Counter()

        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._sockets: list[socket.socket] = []
        self._send_sock: socket.socket | None = None
        self._send_port = 0
        self._wake: socket.socket | None = None

    # --- life cycle ------------------------------------------------------------------

    def start(self) -> None:
        """Bind the sockets (OSError if a port is taken) and start the receive and return-packet threads."""
        if self._threads or self._stop.is_set():
            raise RuntimeError("a Communication object starts once")
        try:
            gc_sock = self._keep(_bound_udp(self.gc_host, self.gc_port))
            team_sock = self._keep(_bound_udp(self.team_bind, self.team_port))
            send_sock = self._keep(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))
            send_sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            send_sock.bind(("", 0))  # a known source port tells our own broadcasts from a namesake's
            wake_read, self._wake = (self._keep(s) for s in socket.socketpair())
        except OSError:
            self._close_sockets()
            raise
        self.gc_port = gc_sock.getsockname()[1]
        self._send_sock, self._send_port = send_sock, send_sock.getsockname()[1]
        handlers = {gc_sock: self._on_control, team_sock: self._on_team}
        self._threads = [
            threading.Thread(
                target=self._receive_loop,
                args=(handlers, wake_read),
                name=f"comm-receive-{self.team}-{self.number}",
                daemon=True,
            ),
            threading.Thread(target=self._return_loop, name=f"comm-return-{self.team}-{self.number}", daemon=True),
        ]
        for thread in self._threads:
            thread.start()
        where = f"GameController on {self.gc_host}:{self.gc_port}, team on {self.team_bind}:{self.team_port}"
        self._log("INFO", f"player {self.team}-{self.number}: {where}, sending to {self.team_host}")

    def stop(self) -> None:
        """End the threads and close the sockets; safe to call more than once, or before start()."""
        if self._stop.is_set():
            return
        self._stop.set()
        if self._wake is not None:
            try:
                self._wake.send(b"x")  # wakes the receive thread out of select()
            except OSError:
                pass
        for thread in self._threads:
            thread.join(timeout=2.0)
        self._close_sockets()

    def __enter__(self) -> Communication:
        self.start()
        return self

    def __exit__(self, *_: object) -> None:
        self.stop()

    # --- what the Core reads and writes -------------------------------------------------

    def game_state(self) -> GameState:
        """The game as last heard from the GameController (or the defaults), with packet counters and age."""
        with self._lock:
            game, last = self._game, self._last_packet
            received, rejected = self._accepted, sum(n for r, n in self._rejected.items() if r.startswith("gc_"))
        age = None if last is None else self._clock() - last
        return dataclasses.replace(game, packets_received=received, packets_rejected=rejected, last_packet_age=age)

    def set_report(
        self, *, fallen: bool, x: float, y: float, theta: float, ball_age: float, ball_x: float, ball_y: float
    ) -> None:
        """What the next return packets say: pose (m, rad, field frame), ball age (s, -1 never seen) and the
        ball relative to the robot (m). Non-finite values are refused when sending, not here."""
        report = ReturnPacket(self.number, self.team, fallen, x, y, theta, ball_age, ball_x, ball_y)
        with self._lock:
            self._report = report

    def send_team_message(self, msg: TeamMessage) -> None:
        """Broadcast `msg` to the team mates. ValueError if it is not from us; ProtocolError if it does not
        encode in 128 bytes; a failed send is counted and logged, not raised (UDP is best effort anyway)."""
        if (msg.team, msg.number) != (self.team, self.number):
            raise ValueError(f"team message from {msg.team}-{msg.number}, but we are {self.team}-{self.number}")
        data = pack_team_message(msg)
        if self._send_sock is None or self._stop.is_set():
            raise RuntimeError("Communication is not running")
        if self._send(data, (self.team_host, self.team_port), "team_send"):
            with self._lock:
                self._team_out += 1
                self._spent()

    def team_mates(self) -> dict[int, tuple[float, TeamMessage]]:
        """Player number -> (receive time, latest message) of every team mate heard so far."""
        with self._lock:
            return dict(self._mates)

    @property
    def counters(self) -> Counters:
        """A snapshot of the counters."""
        with self._lock:
            return Counters(
                accepted=self._accepted,
                rejected=dict(self._rejected),
                team_in=self._team_in,
                team_out=self._team_out,
                returns_sent=self._returns_sent,
                send_errors=dict(self._send_errors),
            )

    @property
    def gc_address(self) -> Address | None:
        """(host, port) the last accepted control packet came from, or None."""
        with self._lock:
            return self._gc_address

    @property
    def message_budget(self) -> int | None:
        """Team messages our team may still send, from the last control packet (None before one)."""
        with self._lock:
            return self._message_budget

    @property
    def budget_left(self) -> int | None:
        """Team messages our team may still send as we reckon it (None before a control packet): every datagram
        sent or heard on our team port (our own echo aside) takes one off, as the GameController counts them, and
        a control packet can only lower it within a half: a packet is older than the messages heard since it was
        made (the officials count at their frame, the packet goes out later and is repeated while they are busy),
        so a budget above ours did not count some of them yet. A packet of another half (firstHalf changed: the
        budget refilled at half time) starts the reckoning anew. Messages of mates we did not hear are not
        counted until a packet tells: pace with a reserve."""
        with self._lock:
            return self._budget_left

    # --- threads ------------------------------------------------------------------------

    def _receive_loop(self, handlers: dict[socket.socket, Handler], wake: socket.socket) -> None:
        with selectors.DefaultSelector() as selector:
            selector.register(wake, selectors.EVENT_READ)
            for sock in handlers:
                selector.register(sock, selectors.EVENT_READ)
            while not self._stop.is_set():
                for key, _ in selector.select():
                    if key.fileobj is wake:
                        return
                    self._receive_one(key.fileobj, handlers[key.fileobj])  # type: ignore[index, arg-type]

    def _receive_one(self, sock: socket.socket, handle: Handler) -> None:
        try:
            data, address = sock.recvfrom(MAX_DATAGRAM)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as exc:  # e.g. an ICMP error reported on the socket: nothing to read, carry on
            self._count(self._rejected, "receive_error", f"receive failed: {exc}")
            return
        try:
            handle(data, address)
        except Exception as exc:  # a bug of ours must not end the thread; say so loudly
            text = f"datagram from {address[0]}:{address[1]} raised {type(exc).__name__}: {exc}"
            self._count(self._rejected, "internal", text, level="ERROR")

    def _return_loop(self) -> None:
        talking = False  # whether the GameController was heard lately, to log when it goes quiet
        while not self._stop.wait(self.return_interval):
            with self._lock:
                address, last, report = self._gc_address, self._last_packet, self._report
            heard = last is not None and self._clock() - last <= self.gc_timeout
            if talking and not heard:
                self._log("WARNING", f"no control packet for {self.gc_timeout:g} s: return packets stop")
            talking = heard
            if heard and address is not None:
                self._send_return(report, (address[0], self.gc_return_port))

    def _send_return(self, report: ReturnPacket, address: Address) -> None:
        try:
            data = pack_return(report)
        except ProtocolError as exc:  # e.g. NaN from localisation; the GameController would refuse it
            self._count(self._send_errors, "return_invalid", f"return packet not sent: {exc}")
            return
        if self._send(data, address, "return_send"):
            with self._lock:
                self._returns_sent += 1

    def _send(self, data: bytes, address: Address, reason: str) -> bool:
        sock = self._send_sock
        try:
            if sock is None:
                raise OSError("socket closed")
            sock.sendto(data, address)
            return True
        except OSError as exc:
            self._count(self._send_errors, reason, f"sending to {address[0]}:{address[1]} failed: {exc}")
            return False

    # --- incoming datagrams ---------------------------------------------------------------

    def _on_control(self, data: bytes, address: Address) -> None:
        try:
            packet = unpack_control(data)
        except ProtocolError as exc:
            self._count(self._rejected, _control_fault(data), f"control packet from {address[0]} refused: {exc}")
            return
        index = next((i for i, t in enumerate(packet.teams) if t.team_number == self.team), None)
        if index is None:
            numbers = " and ".join(str(t.team_number) for t in packet.teams)
            self._count(self._rejected, "gc_other_team", f"control packet from {address[0]} is for teams {numbers}")
            return
        if packet.state >= len(STATES) or packet.set_play >= len(SET_PLAYS):
            text = f"control packet from {address[0]} has state {packet.state}, set play {packet.set_play}"
            self._count(self._rejected, "gc_bad_value", text)
            return
        game = self._game_from(packet, index)
        with self._lock:
            before, was_heard = self._game, self._gc_address is not None
            self._game, self._message_budget = game, packet.teams[index].message_budget
            self._reckon_budget(self._message_budget, game.first_half)
            self._last_packet, self._gc_address = self._clock(), address
            self._accepted += 1
        if not was_heard:
            self._log("INFO", f"GameController heard at {address[0]}:{address[1]}")
        if (before.state, before.penalty) != (game.state, game.penalty):
            self._log("INFO", f"game state {game.state}, penalty {game.penalty}")

    def _game_from(self, packet: ControlPacket, index: int) -> GameState:
        """Our view of a control packet whose teams[index] is our team."""
        ours, theirs = packet.teams[index], packet.teams[1 - index]
        robot = ours.players[self.number - 1]
        return GameState(
            state=STATES[packet.state],
            set_play=SET_PLAYS[packet.set_play],
            first_half=bool(packet.first_half),
            kicking_team=packet.kicking_team,
            secs_remaining=packet.secs_remaining,
            secondary_time=packet.secondary_time,
            team=self.team,
            our_score=ours.score,
            their_score=theirs.score,
            # A code we do not know is still a penalty: the robot stands, which is the safe side.
            penalty=PENALTIES.get(robot.penalty, f"UNKNOWN({robot.penalty})"),
            secs_till_unpenalised=robot.secs_till_unpenalised,
            # A colour code we do not know names no colour: the player keeps the goal --defend gave it.
            colour=COLOURS[ours.field_player_colour].lower() if ours.field_player_colour < len(COLOURS) else "",
        )

    def _on_team(self, data: bytes, address: Address) -> None:
        if address[1] != self._send_port:  # every datagram on our port counts against the budget but our echo
            with self._lock:
                self._spent()
        try:
            msg = unpack_team_message(data)
        except ProtocolError as exc:
            reason = "team_too_long" if len(data) > MAX_SIZE else "team_malformed"
            self._count(self._rejected, reason, f"team message from {address[0]} refused: {exc}")
            return
        if msg.team != self.team:
            self._count(self._rejected, "team_other_team", f"team message from team {msg.team} on our port")
        elif not 1 <= msg.number <= MAX_PLAYERS:
            self._count(self._rejected, "team_bad_number", f"team message from player number {msg.number}")
        elif msg.number == self.number:
            if address[1] == self._send_port:  # our own broadcast coming back: expected, not worth a warning
                self._count(self._rejected, "team_own_echo", "our own team message came back", level="DEBUG")
            else:  # a namesake
                text = f"team message from {address[0]}:{address[1]} claims our number {self.number}"
                self._count(self._rejected, "team_same_number", text)
        else:
            with self._lock:
                self._mates[msg.number] = (self._clock(), msg)
                self._team_in += 1

    # --- helpers --------------------------------------------------------------------------

    def _reckon_budget(self, budget: int, first_half: bool) -> None:
        """A control packet told `budget` (of the half `first_half`): budget_left follows it down, never up
        within a half. Called with the lock held."""
        if self._budget_left is None or first_half != self._budget_half:
            self._budget_left = budget
        else:
            self._budget_left = min(self._budget_left, budget)
        self._budget_half = first_half

    def _spent(self) -> None:
        """One team message of ours went, or one was heard on our port: one less left. Called with the lock held."""
        if self._budget_left is not None:
            self._budget_left -= 1

    def _count(self, table: Counter[str], reason: str, text: str, level: str = "WARNING") -> None:
        """Count one occurrence of `reason`; log it the first time and every LOG_EVERY-th time after."""
        with self._lock:
            table[reason] += 1
            n = table[reason]
        if n % LOG_EVERY == 1 or LOG_EVERY == 1:
            self._log(level, f"{text} [{reason} x{n}]")

    def _log(self, level: str, text: str) -> None:
        try:
            self._log_fn(level, text)
        except Exception:  # a broken log sink must not take the network threads down
            pass

    def _keep(self, sock: socket.socket) -> socket.socket:
        self._sockets.append(sock)
        return sock

    def _close_sockets(self) -> None:
        self._send_sock = None
        for sock in self._sockets:
            sock.close()
        self._sockets.clear()
