"""The GameController's UDP side: control packets out to the players, their return packets in.

`GameControllerLink` sends the latest control packet (set by the match runner with `set_packet`, from
station/match/game_controller.py) every `interval` s, numbering each, and at once, three times, when the state,
the score, the kick-off or a penalty changed (as the league's GameController bursts after a change). It
listens for return packets on its own port and keeps each robot's latest; anything wrong that arrives is
counted by reason and logged (the first time and every 100th), never raised.

On one machine, players bind the loopback broadcast address (player/communication.py): sending to
127.255.255.255 reaches them all. Tests may send to one player's port instead.
"""

from __future__ import annotations

import dataclasses
import logging
import selectors
import socket
import threading
import time
from collections import Counter

from protocol.errors import ProtocolError
from protocol.gamecontroller import (
    CONTROL_PORT,
    RETURN_PORT,
    RETURN_SIZE,
    ControlPacket,
    ReturnPacket,
    pack_control,
    unpack_return,
)

LOOPBACK_BROADCAST = "127.255.255.255"
INTERVAL = 0.5  # s between control packets (the league's about 2 Hz)
BURST = 3  # packets sent at once after a change
MAX_DATAGRAM = 65535  # bytes: an oversized datagram is read whole and refused by its length
LOG_EVERY = 100  # a repeated problem is logged the first time and every LOG_EVERY-th time

log = logging.getLogger(__name__)
Address = tuple[str, int]


@dataclasses.dataclass(frozen=True)
class HeardReturn:
    """A robot's latest return packet and when it came (s, time.monotonic)."""

    packet: ReturnPacket
    received: float
    address: Address


def news(packet: ControlPacket) -> tuple:
    """What a packet says to the players that is worth a burst: everything but the clocks and its number."""
    teams = tuple((t.team_number, t.score, tuple(r.penalty for r in t.players)) for t in packet.teams)
    return (packet.state, packet.set_play, packet.game_phase, packet.first_half, packet.kicking_team, teams)


class GameControllerLink:
    """Control packets out over UDP, return packets in; `start()` binds and starts, `stop()` ends it."""

    def __init__(
        self,
        *,
        host: str = LOOPBACK_BROADCAST,
        port: int = CONTROL_PORT,
        return_host: str = "127.0.0.1",
        return_port: int = RETURN_PORT,
        interval: float = INTERVAL,
    ) -> None:
        """host, port: where control packets go (a broadcast address, or one player's address in a test).
        return_host, return_port: where return packets are heard (port 0 picks a free one: see `return_port`
        after start). interval: s between control packets."""
        if not interval > 0:
            raise ValueError(f"interval {interval}: must be positive")
        self.host, self.port = host, port
        self.return_host, self.return_port = return_host, return_port
        self.interval = interval
        self._lock = threading.Lock()
        self._packet: ControlPacket | None = None
        self._number = 0  # packets sent
        self._burst = 0  # packets still to send at once
        self._returns: dict[tuple[int, int], HeardReturn] = {}
        self._refused: Counter[str] = Counter()
        self._send_errors = 0
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._threads: list[threading.Thread] = []
        self._send_sock: socket.socket | None = None
        self._return_sock: socket.socket | None = None

    # --- life cycle -------------------------------------------------------------------------------------------

    def start(self) -> None:
        """Bind the sockets (OSError if the return port is taken) and start the send and receive threads."""
        if self._threads or self._stop.is_set():
            raise RuntimeError("a GameControllerLink starts once")
        send = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        send.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        receive = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            receive.bind((self.return_host, self.return_port))
        except OSError:
            send.close()
            receive.close()
            raise
        receive.setblocking(False)
        self._send_sock, self._return_sock = send, receive
        self.return_port = receive.getsockname()[1]
        self._threads = [
            threading.Thread(target=self._send_loop, name="gc-send", daemon=True),
            threading.Thread(target=self._receive_loop, name="gc-receive", daemon=True),
        ]
        for thread in self._threads:
            thread.start()
        log.info(
            "GameController: packets to %s:%d, return packets on %s:%d",
            self.host,
            self.port,
            self.return_host,
            self.return_port,
        )

    def stop(self) -> None:
        """End the threads and close the sockets; safe to call twice, or before start()."""
        if self._stop.is_set():
            return
        self._stop.set()
        self._wake.set()
        for thread in self._threads:
            thread.join(timeout=2.0)
        for sock in (self._send_sock, self._return_sock):
            if sock is not None:
                sock.close()

    def __enter__(self) -> GameControllerLink:
        self.start()
        return self

    def __exit__(self, *_: object) -> None:
        self.stop()

    # --- what the match runner uses ---------------------------------------------------------------------------

    def set_packet(self, packet: ControlPacket) -> None:
        """The game now; sent from the next tick on, and at once (BURST times) if it says something new."""
        with self._lock:
            new = self._packet is None or news(self._packet) != news(packet)
            self._packet = packet
            if new:
                self._burst = BURST
        if new:
            self._wake.set()

    def returns(self) -> dict[tuple[int, int], HeardReturn]:
        """(team number, player number) -> the latest return packet heard from that robot."""
        with self._lock:
            return dict(self._returns)

    @property
    def sent(self) -> int:
        """Control packets sent so far."""
        with self._lock:
            return self._number

    @property
    def refused(self) -> dict[str, int]:
        """Return packets (or other datagrams) refused so far, by reason."""
        with self._lock:
            return dict(self._refused)

    # --- threads ----------------------------------------------------------------------------------------------

    def _send_loop(self) -> None:
        next_tick = time.monotonic()
        while not self._stop.is_set():
            with self._lock:
                packet, burst = self._packet, self._burst > 0
                if burst:
                    self._burst -= 1
            if packet is not None and (burst or time.monotonic() >= next_tick):
                self._send(packet)
                next_tick = time.monotonic() + self.interval
                if burst:
                    continue
            self._wake.wait(max(0.0, next_tick - time.monotonic()) if packet is not None else self.interval)
            self._wake.clear()

    def _send(self, packet: ControlPacket) -> None:
        assert self._send_sock is not None
        with self._lock:
            number = self._number
        try:
            self._send_sock.sendto(
                pack_control(dataclasses.replace(packet, packet_number=number % 256)), (self.host, self.port)
            )
        except (OSError, ProtocolError) as exc:
            with self._lock:
                self._send_errors += 1
                errors = self._send_errors
            if errors == 1 or errors % LOG_EVERY == 0:
                log.warning("GameController: control packet %d not sent (%d so far): %s", number, errors, exc)
            return
        with self._lock:
            self._number += 1

    def _receive_loop(self) -> None:
        assert self._return_sock is not None
        with selectors.DefaultSelector() as selector:
            selector.register(self._return_sock, selectors.EVENT_READ)
            while not self._stop.is_set():
                if not selector.select(timeout=0.1):
                    continue
                try:
                    data, address = self._return_sock.recvfrom(MAX_DATAGRAM)
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:
                    return  # closed by stop()
                self._on_return(data, address)

    def _on_return(self, data: bytes, address: Address) -> None:
        try:
            packet = unpack_return(data)
        except ProtocolError as exc:
            reason = "length" if len(data) != RETURN_SIZE else "content"
            with self._lock:
                self._refused[reason] += 1
                count = self._refused[reason]
            if count == 1 or count % LOG_EVERY == 0:
                log.warning(
                    "GameController: return packet from %s:%d refused (%s, %d so far): %s",
                    address[0],
                    address[1],
                    reason,
                    count,
                    exc,
                )
            return
        with self._lock:
            self._returns[(packet.team_number, packet.player_number)] = HeardReturn(packet, time.monotonic(), address)
