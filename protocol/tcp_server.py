"""What the TCP servers share (the player's Dock and console, the world's station link and body links):
listening, accepting, their threads, a cap on connections, what waits to be sent to a peer, its writer, the
commands waiting for the owner's loop (the player's Core, the world's), closing.

A TcpServer binds host:port, accepts connections on a thread of its own and serves each on a
thread of its own (`serve(sock, "host:port")`), which may start more with `spawn`. Beyond
`max_connections` a connection is refused with the owner's words (`refusal()`) and a log line.
The cap counts every connection being served, from accept to the end of `serve`: those still in
their handshake or token check too (each costs a thread all the same). So an owner gives a peer
that has not proved itself a short deadline, or tokenless peers could hold every place; and it may
cap those apart (`max_unproven`, in all and from one host) until it calls `proven(address)`, so
that peers which never prove themselves cannot take the places of those that did. Refusals are
counted (`refused`) and logged the 1st, 2nd, 4th, 8th... time (protocol/throttle.py).
`close` stops accepting; `join` then waits for every thread.
The station servers and the body link speak framed msgpack with a handshake, the console lines of text:
that stays theirs.

What a peer sends can hold neither the Core nor unbounded memory: an `Outbox` per peer bounds
what waits for it (monitor data goes oldest first; answers are never dropped, and a peer that does
not read them stops being read once ANSWERS_UNSENT answers or ANSWER_BYTES bytes of them wait),
and a `CommandInbox` bounds the commands waiting for the Core (one that does not fit is answered
busy, and counted).

A `CommandServer` is a TcpServer with both: the peers it serves (each a `Peer`: an address, an
Outbox, a way to write a batch and to close), a writer thread per peer, and one inbox for the
commands they send. A station server (protocol/station_server.py) and the console are each a
`TcpCommandSource`: a command source of their owner's loop (take_commands, reply, refused) served by a
CommandServer, with their own protocol on top.
"""

from __future__ import annotations

import ipaddress
import logging
import os
import select
import socket
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any, Generic, Protocol, TypeVar

from protocol.errors import quote
from protocol.framing import DRAIN_BYTES
from protocol.messages import Command, CommandResult
from protocol.throttle import worth_logging

log = logging.getLogger("protocol.tcp_server")

JOIN_TIMEOUT = 2.0  # s to wait for each thread when stopping
REFUSAL_LINGER = 0.5  # s a refused peer has to read why before its socket closes
INBOX_LENGTH = 256  # commands waiting for the Core, from all peers of one server
ANSWERS_UNSENT = 256  # answers waiting for a peer before its reader stops reading it
ANSWER_BYTES = 1 << 20  # bytes of answers waiting for a peer before its reader stops reading it
MAX_LINGERING = 32  # refused sockets a server drains at once before closing them; beyond, the oldest closes now
LINGER_POLL = 0.05  # s between two looks at the lingering sockets
T = TypeVar("T")
Origin = TypeVar("Origin")


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and 'localhost'."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class TcpServer:
    """A listening socket whose accept thread hands each connection on, and the threads serving them."""

    def __init__(
        self,
        what: str,
        serve: Callable[[socket.socket, str], None],
        *,
        host: str,
        port: int,
        token: str | None,
        max_connections: int,
        refusal: Callable[[], bytes],
        backlog: int = 8,
        max_unproven: int | None = None,
        max_unproven_per_host: int | None = None,
        busy: Callable[[], bytes] | None = None,
    ) -> None:
        """`what` names the server in thread names and errors ("dock", "console").

        `serve(sock, address)` speaks the owner's protocol on a thread of its own, a connection's whole
        life; at most `max_connections` at once, counted from accept (those not yet through their handshake
        or token check too), and the next ones get `refusal()` (bytes of the owner's protocol saying why)
        and are closed. With `max_unproven`, at most that many connections (and `max_unproven_per_host` from
        one host other than `host` itself: on loopback every local process shares it) are served before the
        owner calls `proven(address)`; the next ones get `busy()` (default `refusal()`).
        Beyond loopback a server needs a shared token (DESIGN.md, safety defaults); the owner checks what
        a client sends against it, in its own protocol.
        """
        if not is_loopback(host) and not token:
            raise ValueError(f"the {what} listens on {host}, beyond loopback: that needs --token")
        if max_connections < 1:
            raise ValueError(f"the {what} needs to take at least one connection, not {max_connections}")
        self.what, self.host, self.backlog = what, host, backlog
        self.max_connections = max_connections
        self._serve, self._refusal, self._busy = serve, refusal, busy or refusal
        self.max_unproven, self.max_unproven_per_host = max_unproven, max_unproven_per_host
        self._unproven: dict[str, str] = {}  # address -> host of the connections not yet proven
        self._requested_port = port
        self._socket: socket.socket | None = None
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()
        self._connections = 0  # being served now, from accept to the end of serve
        self._lingering = Lingering()
        self.refused = 0  # connections refused for the cap
        self.running = False  # False once close() is called: serving threads end their loops

    def start(self) -> None:
        """Bind, listen and start accepting; OSError naming the server and address if it cannot bind."""
        server = socket.socket(socket.AF_INET6 if ":" in self.host else socket.AF_INET, socket.SOCK_STREAM)
        server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            server.bind((self.host, self._requested_port))
        except OSError as exc:
            server.close()
            raise OSError(f"{self.what} cannot listen on {self.host}:{self._requested_port}: {exc.strerror}") from None
        server.listen(self.backlog)
        self._socket = server
        self.running = True
        self.spawn(self._accept_loop, f"{self.what}-accept")
        self.spawn(self._lingering.run, f"{self.what}-refused", lambda: self.running)

    @property
    def port(self) -> int:
        """The port actually bound (useful with port 0)."""
        assert self._socket is not None, f"{self.what} not started"
        return self._socket.getsockname()[1]

    def spawn(self, target: Callable[..., None], name: str, *args: Any) -> None:
        """Run `target(*args)` on a daemon thread that join() waits for."""
        t = threading.Thread(target=target, name=name, args=args, daemon=True)
        self._threads = [x for x in self._threads if x.is_alive()] + [t]
        t.start()

    def close(self) -> None:
        """Stop accepting and close the listening socket; safe to call twice."""
        self.running = False
        self._lingering.wake()
        if self._socket is not None:
            try:
                self._socket.shutdown(socket.SHUT_RDWR)  # wakes the thread blocked in accept()
            except OSError:
                pass
            self._socket.close()

    def join(self) -> None:
        """Wait for the accept thread and every spawned thread (after close, and after closing the clients)."""
        for t in self._threads:
            t.join(timeout=JOIN_TIMEOUT)

    @property
    def connections(self) -> int:
        """Connections being served now (in their handshake or after it)."""
        with self._lock:
            return self._connections

    def _accept_loop(self) -> None:
        # Nothing here waits for a peer: a refused one is told why at once and left to Lingering to close.
        while self.running:
            try:
                sock, addr = self._socket.accept()  # type: ignore[union-attr]
            except OSError:
                return
            address = f"{addr[0]}:{addr[1]}"
            with self._lock:
                refusal = self._refusal_reason(addr[0])
                if refusal is not None:
                    self.refused += 1
                    refused = self.refused
                else:
                    self._connections += 1
                    self._unproven[address] = addr[0]
            if refusal is not None:
                why, words = refusal
                if worth_logging(refused):
                    log.warning("%s refused %s: %s (%d refused so far)", self.what, address, why, refused)
                self._lingering.refuse(sock, words())
            else:
                self.spawn(self._serve_counted, f"{self.what}-{address}", sock, address)

    def _refusal_reason(self, host: str) -> tuple[str, Callable[[], bytes]] | None:
        """Why a connection from `host` is refused now, and the words that tell it (None: it is let in); under
        the lock."""
        if self._connections >= self.max_connections:
            return f"it takes at most {self.max_connections} at once", self._refusal
        if self.max_unproven is not None and len(self._unproven) >= self.max_unproven:
            return f"{self.max_unproven} connections are still opening", self._busy
        from_host = sum(1 for h in self._unproven.values() if h == host)
        per_host = self.max_unproven_per_host if host != self.host else None  # not the machine's own processes
        if per_host is not None and from_host >= per_host:
            return f"{from_host} connections from {host} are still opening", self._busy
        return None

    def proven(self, address: str) -> None:
        """The connection from `address` proved itself (the owner's handshake, its claim): no longer capped as
        unproven."""
        with self._lock:
            self._unproven.pop(address, None)

    def _serve_counted(self, sock: socket.socket, address: str) -> None:
        try:
            self._serve(sock, address)
        finally:
            with self._lock:
                self._connections -= 1
                self._unproven.pop(address, None)


class Lingering:
    """Refused sockets waiting to be closed, drained on one thread (`run`), so that a refusal costs the accept
    thread no wait: each is told why at once, then closed once its peer closes, REFUSAL_LINGER s pass or
    DRAIN_BYTES came (as `close_draining`); at most MAX_LINGERING at once, the oldest closed first."""

    def __init__(self) -> None:
        self._socks: dict[socket.socket, tuple[float, int]] = {}  # socket -> (deadline, bytes drained), oldest first
        self._cond = threading.Condition()

    def refuse(self, sock: socket.socket, why: bytes) -> None:
        """Send `why` (never blocks: a refusal is small, and a peer that does not read loses it) and stop sending;
        the socket is closed later."""
        try:
            sock.setblocking(False)
            sock.send(why)
            sock.shutdown(socket.SHUT_WR)
        except OSError:  # the peer is gone, or its window is full: it may never learn why
            sock.close()
            return
        with self._cond:
            if len(self._socks) >= MAX_LINGERING:
                oldest = next(iter(self._socks))
                del self._socks[oldest]
                oldest.close()
            self._socks[sock] = (time.monotonic() + REFUSAL_LINGER, 0)
            self._cond.notify_all()

    def run(self, running: Callable[[], bool]) -> None:
        """Drain and close the lingering sockets until `running()` is false (then close what is left)."""
        while running():
            with self._cond:
                self._cond.wait_for(lambda: self._socks or not running(), LINGER_POLL * 10)
                socks = list(self._socks)
            if not socks:
                continue
            try:
                readable, _, _ = select.select(socks, [], [], LINGER_POLL)
            except (OSError, ValueError):  # one was closed meanwhile (pushed out): look again
                readable = []
            now = time.monotonic()
            with self._cond:
                for sock in socks:
                    if sock not in self._socks:
                        continue
                    deadline, drained = self._socks[sock]
                    if sock in readable:
                        try:
                            data = sock.recv(1 << 16)
                        except OSError:
                            data = b""
                        if not data:
                            deadline = now  # the peer closed (or is gone): close ours
                        drained += len(data)
                    if now >= deadline or drained >= DRAIN_BYTES:
                        del self._socks[sock]
                        sock.close()
                    else:
                        self._socks[sock] = (deadline, drained)
        with self._cond:
            for sock in self._socks:
                sock.close()
            self._socks.clear()

    def wake(self) -> None:
        """Have `run` look at `running()` now."""
        with self._cond:
            self._cond.notify_all()


class Outbox(Generic[T]):
    """What waits to be sent to one peer, in order, taken by that peer's writer thread (`run`).

    `post` is for monitor data: at most `length` posts wait, and when one more comes the oldest post
    goes (counted in `dropped`), so a slow peer never holds the sender up. `answer` is for replies and
    refusals: none is dropped, and the peer's reader calls `wait_for_room` before reading on, so a peer
    that does not read its answers stops being read (TCP then holds it up, not our memory) once
    `answers` of them, or `answer_bytes` bytes (by `size(item)`), wait. Answers the writer has taken
    and not sent yet are not counted: at most twice the bound is held.

    A writer may run as a batch thread (`run(send, batch=True)`): woken by a post, it then does not preempt the
    poster's loop (the Core's frame). But a peer waits for its answers, and a batch thread woken on a loaded
    machine waited ~170 ms for a core, each reply with it: so while an answer waits the writer runs with the
    default scheduling, and goes back to batch once no answer waits.
    """

    def __init__(
        self, length: int, size: Callable[[T], int], answers: int = ANSWERS_UNSENT, answer_bytes: int = ANSWER_BYTES
    ) -> None:
        self.length, self.size, self.answers, self.answer_bytes = length, size, answers, answer_bytes
        self._items: deque[tuple[T, bool]] = deque()  # (item, is an answer)
        self._posts = 0  # posts among _items
        self._answer_bytes = 0  # size of the answers among _items
        self._in_flight = 0  # items the writer took and has not sent yet
        self._batch_writer: int | None = None  # native id of the writer while it runs as a batch thread
        self.wake = threading.Condition()
        self.alive = True
        self.dropped = 0  # posts dropped because the peer was slow
        self.sent = 0

    def post(self, *items: T) -> None:
        """Queue monitor data, in order (never blocks; the oldest post goes when `length` wait); one wake-up."""
        with self.wake:
            if not self.alive:
                return
            for item in items:
                if self._posts == self.length:
                    oldest = next(i for i, (_, answer) in enumerate(self._items) if not answer)
                    del self._items[oldest]
                    self._posts -= 1
                    self.dropped += 1
                self._items.append((item, False))
                self._posts += 1
            self.wake.notify_all()

    def answer(self, *items: T) -> None:
        """Queue answers (never blocks, never drops; the peer's reader keeps their number bounded)."""
        with self.wake:
            if not self.alive:
                return
            self._items.extend((item, True) for item in items)
            self._answer_bytes += sum(self.size(item) for item in items)
            if self._batch_writer is not None:  # promptly, before it wakes: see the class doc
                schedule_as_batch(False, self._batch_writer)
                self._batch_writer = None
            self.wake.notify_all()

    def wait_for_room(self) -> bool:
        """Block while `answers` answers, or `answer_bytes` bytes of them, wait to be sent; False once closed."""
        with self.wake:
            self.wake.wait_for(
                lambda: (
                    not self.alive
                    or (len(self._items) - self._posts < self.answers and self._answer_bytes < self.answer_bytes)
                )
            )
            return self.alive

    def flush(self, timeout: float) -> bool:
        """Wait until everything queued is sent (or `timeout` s); whether it was."""
        with self.wake:
            return self.wake.wait_for(lambda: not self._items and not self._in_flight, timeout)

    def close(self) -> bool:
        """Take nothing more; the writer sends what waits and ends. Whether it was open."""
        with self.wake:
            was_alive, self.alive = self.alive, False
            self.wake.notify_all()
        return was_alive

    def run(self, send: Callable[[list[T]], None], batch: bool = False) -> None:
        """The writer: `send` what waits, in batches, until closed and empty; with `batch`, a batch thread while
        no answer waits (see the class doc).

        Returns if `send` raises OSError (the peer is gone); any other exception goes to the caller, who
        must drop the peer all the same (try/finally): a writer that is gone sends nothing more.
        """
        try:
            self._write(send, batch)
        finally:
            with self.wake:  # its thread id may be another thread's once it ends
                self._batch_writer = None

    def _write(self, send: Callable[[list[T]], None], batch: bool) -> None:
        while True:
            with self.wake:
                no_answer = self._posts == len(self._items)
                if batch and self._batch_writer is None and no_answer:
                    batch = schedule_as_batch()  # False where refused: then never again
                    self._batch_writer = threading.get_native_id() if batch else None
                self.wake.wait_for(lambda: self._items or not self.alive)
                if not self._items:
                    return
                batch = [item for item, _ in self._items]
                self._items.clear()
                self._posts, self._answer_bytes, self._in_flight = 0, 0, len(batch)
                self.wake.notify_all()  # a reader waiting for room has it now
            try:
                send(batch)
                self.sent += len(batch)
            except OSError:
                return
            finally:
                with self.wake:
                    self._in_flight = 0
                    self.wake.notify_all()


class CommandInbox(Generic[Origin]):
    """Commands from one server's peers, waiting for the Core (which takes them once a frame).

    At most `length` wait; one more is refused: `offer` gives the busy answer to send back, and
    `refused` counts them (PlayerStatus shows it).
    """

    def __init__(self, what: str, length: int = INBOX_LENGTH) -> None:
        self.what, self.length = what, length
        self._waiting: deque[tuple[Origin, Command]] = deque()
        self._lock = threading.Lock()
        self.refused = 0

    def offer(self, origin: Origin, command: Command) -> CommandResult | None:
        """Queue `command` from `origin`; None if queued, else the answer that refuses it (counted)."""
        with self._lock:
            if len(self._waiting) < self.length:
                self._waiting.append((origin, command))
                return None
            self.refused += 1
        text = (
            f"busy: {self.length} commands already wait to be run (the {self.what}'s limit); "
            f"{quote(command.name)} not run, send it again later"
        )
        return CommandResult(command.id, False, text)

    def take(self) -> list[tuple[Origin, Command]]:
        """Every waiting command, oldest first; the inbox is empty after."""
        with self._lock:
            out = list(self._waiting)
            self._waiting.clear()
        return out

    def __len__(self) -> int:
        with self._lock:
            return len(self._waiting)


class Peer(Protocol):
    """What a CommandServer serves: one connection, with what waits to be sent to it."""

    address: str
    outbox: Outbox[Any]

    def write(self, batch: list[Any]) -> None:
        """Send `batch` now (the writer thread's job: see Outbox.run); OSError once the peer is gone."""

    def close(self, linger: float) -> None:
        """Close the connection; `linger` > 0: drain what the peer still sends first (close_draining)."""


P = TypeVar("P", bound=Peer)
Source = TypeVar("Source", bound="TcpCommandSource[Any]")


class CommandServer(TcpServer, Generic[P]):
    """A TcpServer whose peers each have an Outbox and a writer thread, and send commands for the Core.

    The owner's `serve` speaks its protocol: it `add`s a peer once it is let in (listed, and its writer
    started) and `drop`s it when its reader ends. A peer is closed once, by whoever drops it first: its
    reader, its writer after a failed send, or `stop`.
    """

    def __init__(self, what: str, peer_kind: str, serve: Callable[[socket.socket, str], None], **server: Any) -> None:
        """`peer_kind` names a peer in log lines ("station", "console session"); `server`: TcpServer's options."""
        super().__init__(what, serve, **server)
        self.peer_kind = peer_kind
        self.inbox: CommandInbox[P] = CommandInbox(what)
        self._peers: list[P] = []
        self._peers_lock = threading.Lock()
        self._dropped_closed = 0  # monitor data dropped for peers that are gone

    def add(self, peer: P) -> None:
        """List `peer` (it gets what is sent to every peer) and start its writer."""
        with self._peers_lock:
            self._peers.append(peer)
        self.spawn(self._write_loop, f"{self.what}-writer-{peer.address}", peer)

    def peers(self) -> list[P]:
        """The peers listed now (a copy)."""
        with self._peers_lock:
            return list(self._peers)

    def drop(self, peer: P, linger: float = 0.0, flush: float = 0.0) -> None:
        """Stop serving `peer`: unlist it and close it, once (the first caller closes; later calls do nothing).

        `flush` > 0 (its reader only): first give its writer that long to send what waits, so that the last
        answer (why it is closed, "bye") goes out; `linger` > 0 (its reader only): then drain what the peer
        still sends before closing, so that a reset does not destroy that answer.
        """
        if flush > 0:
            self._unlist(peer)  # nothing more is sent to it while its last answers go out
            peer.outbox.flush(flush)
        if not peer.outbox.close():
            return
        self._unlist(peer)
        peer.close(linger)

    def stop(self) -> None:
        """Stop accepting, close every peer, wait for every thread; safe to call twice."""
        self.close()
        for peer in self.peers():
            self.drop(peer)
        self.join()

    @property
    def dropped(self) -> int:
        """Monitor data dropped because a peer was slow, over the server's life."""
        with self._peers_lock:
            return self._dropped_closed + sum(peer.outbox.dropped for peer in self._peers)

    def _unlist(self, peer: P) -> None:
        with self._peers_lock:
            if peer in self._peers:
                self._peers.remove(peer)
                self._dropped_closed += peer.outbox.dropped

    def _write_loop(self, peer: P) -> None:
        try:
            peer.outbox.run(peer.write, batch=True)
        except Exception:  # a bug, not the peer: say so; the peer is dropped all the same
            log.exception("%s %s: its writer failed; dropping it", self.peer_kind, peer.address)
        finally:
            self.drop(peer)  # the send failed, or the peer was dropped already (then this does nothing)


def schedule_as_batch(batch: bool = True, thread: int = 0) -> bool:
    """Schedule a thread (`thread`: its native id; 0, the calling one: a peer's writer, the log recorder's) as a
    batch thread, or with `batch` False back to the default, where the system allows; whether it is now. Woken
    by its owner's post, a batch thread waits for a free core instead of preempting the owner's loop (the Core's
    frame) on this one. The owner's loop holds the GIL anyway, so preempting it only delays both."""
    try:
        os.sched_setscheduler(thread, os.SCHED_BATCH if batch else os.SCHED_OTHER, os.sched_param(0))  # Linux
    except (AttributeError, OSError):  # not Linux, or not allowed: the default scheduling
        return False
    return True


class TcpCommandSource(Generic[P]):
    """A command source of the Core served over TCP (the Dock, the console): its lifecycle and its commands.

    The owner makes the CommandServer (its protocol is `serve`) and answers commands itself (`reply`).
    """

    def __init__(self, server: CommandServer[P]) -> None:
        self._server = server

    def start(self: Source) -> Source:
        """Bind and start accepting; OSError naming the server and address if it cannot bind."""
        self._server.start()
        return self

    @property
    def port(self) -> int:
        """The port actually bound (useful with port 0)."""
        return self._server.port

    def stop(self) -> None:
        """Close every peer and the listening socket, wait for their threads; safe to call twice."""
        self._server.stop()

    def take_commands(self) -> list[tuple[P, Command]]:
        """Commands received since the last call, oldest first."""
        return self._server.inbox.take()

    @property
    def refused(self) -> int:
        """Commands refused (answered busy) because the inbox was full, over the server's life."""
        return self._server.inbox.refused
