"""The player's line-based console (report Sec. 2.1, "telnet client"): `nc 127.0.0.1 PORT` or `telnet`.

It streams the player's log and takes one command per line::

    help                          every command, with its arguments
    status                        the loop's health
    get                           the modules that have parameters
    get walk                      a module's parameters; `get walk fLocH` one of them
    set walk fLocH=0.02 pStep=40  change parameters (checked by the module)
    walk forward=0.2 turn=0.5     any command of the player's CommandTable, as the dock takes them
    special_action kick           (positional arguments in the command's order)
    log off | log on | log DEBUG  this session's log lines
    quit

The line syntax (arguments, typed values, `get`/`set`, the replies' text) is
player.console_syntax's; this module is the sessions and TCP. Commands run on the Core's
thread through the same CommandTable as the dock's (the Core takes them with the dock's),
so the console can do what a station can.

A line longer than MAX_LINE bytes ends the session with an error saying so (the stream
cannot be trusted to be lines); at most MAX_CLIENTS sessions at once, the next is told so.
A session's last words reach the client before its socket closes: what the client still
sends is drained first (a reset would destroy them).
Each command's answer is matched to it by id: an answer that comes after its command
timed out is dropped, with a log line, and never taken for the next command's.

It listens on 127.0.0.1 unless told otherwise; beyond loopback a session must first
send `token T` (the dock's shared token), as a station must in its handshake, within
AUTH_TIMEOUT s (a session counts under MAX_CLIENTS from the start, so one that never
authenticates must not hold its place; without a token there is no deadline: a user may
idle). A station that already authenticated on the dock gets a one-time ticket for this
from the `console` command.
"""

from __future__ import annotations

import itertools
import logging
import secrets
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

from player.commands import CommandTable
from player.console_syntax import (
    ConsoleSyntaxError,
    bind_positional,
    help_lines,
    parameter_modules,
    parameters_command,
    parse_line,
    result_lines,
)
from player.log_forwarder import LogForwarder
from protocol.errors import quote
from protocol.framing import close_draining
from protocol.messages import Command, CommandResult
from protocol.tcp_server import CommandServer, Outbox, TcpCommandSource

log = logging.getLogger("player.console")

MAX_LINE = 4096  # bytes: a longer line ends the session
MAX_CLIENTS = 8
CLIENT_QUEUE = 2000  # log lines waiting for a slow client before the oldest are dropped
FAREWELL_S = 1.0  # s the writer has to send a session's last lines, and the client to read them
AUTH_TIMEOUT = 10.0  # s a session that needs a token has to give it
COMMAND_TIMEOUT = 10.0  # s to wait for the Core to answer a command before saying so
TICKET_SECONDS = 60.0  # how long a ticket from the `console` command stays valid
LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")


def _strip_telnet(data: bytes) -> bytes:
    """Remove telnet negotiation (IAC sequences) a telnet client may send."""
    if b"\xff" not in data:
        return data
    out, i = bytearray(), 0
    while i < len(data):
        b = data[i]
        if b == 0xFF and i + 1 < len(data):
            cmd = data[i + 1]
            if cmd == 0xFF:
                out.append(0xFF)
                i += 2
            elif 251 <= cmd <= 254:  # WILL, WONT, DO, DONT + option
                i += 3
            elif cmd == 250:  # sub-negotiation up to IAC SE
                end = data.find(b"\xff\xf0", i)
                i = len(data) if end < 0 else end + 2
            else:
                i += 2
        else:
            out.append(b)
            i += 1
    return bytes(out)


class Session:
    """One console connection: its socket, its outgoing lines, whether it is let in, the command it waits for."""

    def __init__(self, sock: socket.socket, address: str, authenticated: bool) -> None:
        self.sock = sock
        self.address = address
        self.authenticated = authenticated
        self.log_level: int | None = logging.INFO  # None: no log lines
        self.outbox: Outbox[str] = Outbox(CLIENT_QUEUE, len)  # log lines may be dropped, answers never
        self.show_key: dict[int, str] = {}  # command id -> key of its value to show ("": a `get MODULE`'s values)
        self.answered = threading.Event()  # set by the reply to the command this session waits for
        self._waiting_for: int | None = None  # id of that command; guarded by _lock
        self._lock = threading.Lock()

    @property
    def alive(self) -> bool:
        return self.outbox.alive

    def send(self, *lines: str) -> None:
        """Queue lines that answer the user (never blocks, never dropped)."""
        self.outbox.answer(*lines)

    def send_log(self, line: str) -> None:
        """Queue a log line (never blocks; the oldest go when the client is far behind)."""
        self.outbox.post(line)

    def expect(self, command_id: int) -> None:
        """From now on this session waits for the answer to command `command_id`."""
        with self._lock:
            self._waiting_for = command_id
            self.answered.clear()

    def claim(self, command_id: int | None) -> bool:
        """Whether `command_id` is the command this session waits for; if so it waits no more.

        The reply claims its command to print it; a timed-out wait claims it (None: whichever it
        was) to give up on it. Only one of them gets it, so a late reply is never printed.
        """
        with self._lock:
            if self._waiting_for is None or command_id not in (None, self._waiting_for):
                return False
            self._waiting_for = None
            return True

    def write(self, lines: list[str]) -> None:
        """Send `lines` now, each ended by CR LF (the writer's job: see Outbox.run)."""
        self.sock.sendall("".join(f"{line}\r\n" for line in lines).encode("utf-8", "replace"))

    def close(self, linger: float = 0.0) -> None:
        """Close the socket (the Console's CommandServer does, once: see CommandServer.drop).

        `linger` > 0 from its reader only: drain what the client still sends before closing, so that the
        last line (why it is closed) is not lost to a reset.
        """
        self.answered.set()  # nobody waits for an answer on a closed session
        close_draining(self.sock, linger)


class Console(TcpCommandSource[Session]):
    """TCP console server; a command source of the Core (take_commands / reply), like the Dock."""

    def __init__(
        self,
        commands: CommandTable,
        *,
        host: str = "127.0.0.1",
        port: int = 0,
        token: str | None = None,
        name: str = "player",
        command_timeout: float = COMMAND_TIMEOUT,
        auth_timeout: float = AUTH_TIMEOUT,
    ) -> None:
        """`command_timeout`: s a session waits for the Core to answer a command before saying so;
        `auth_timeout`: s a session has to give the token, when one is needed."""
        super().__init__(CommandServer(
            "console", "console session", self._serve, host=host, port=port, token=token,
            max_connections=MAX_CLIENTS, refusal=lambda: f"console busy: {MAX_CLIENTS} sessions already\r\n".encode(),
            backlog=MAX_CLIENTS,
        ))
        self.commands = commands
        self.host, self.token, self.name = host, token, name
        self.command_timeout = command_timeout
        self.auth_timeout = auth_timeout
        self._lock = threading.Lock()  # guards the tickets
        self._ids = itertools.count(1)
        self._tickets: dict[str, float] = {}  # one-time ticket -> expiry (monotonic s)

    @property
    def needs_token(self) -> bool:
        return self.token is not None

    def register(self, commands: CommandTable) -> None:
        """Add the `console` command: where the console listens, and a one-time ticket if it needs a token."""
        commands.add("console", self.describe)

    def describe(self) -> tuple[str, Any]:
        """Where the console listens (host, port) and, if it needs a token, a one-time ticket valid for a minute."""
        ticket = self.issue_ticket() if self.needs_token else None
        value = {"host": self.host, "port": self.port, "ticket": ticket}
        return f"console on {self.host}:{self.port}", value

    def issue_ticket(self) -> str:
        """A token good for one session in the next TICKET_SECONDS."""
        ticket = secrets.token_hex(16)
        now = time.monotonic()
        with self._lock:
            self._tickets = {t: until for t, until in self._tickets.items() if until > now}
            self._tickets[ticket] = now + TICKET_SECONDS
        return ticket

    # --- used by the Core (through Outlets) ----------------------------------------------

    def reply(self, session: Session, result: CommandResult) -> None:
        """Print a command's result in the session that typed it, if that session still waits for it."""
        if not session.claim(result.id):
            session.show_key.pop(result.id, None)
            log.warning("console session %s: late answer to command %d dropped (%s)", session.address, result.id,
                        "ok" if result.ok else "error")
            return
        session.send(*result_lines(result, session.show_key.pop(result.id, None)))
        session.answered.set()

    def broadcast_log(self, level: int, line: str) -> None:
        """Send a log line to every session that wants this level."""
        for s in self._server.peers():
            if s.authenticated and s.log_level is not None and level >= s.log_level:
                s.send_log(line)

    def log_handler(self, clock: Callable[[], float]) -> logging.Handler:
        """A logging handler that streams records to the sessions; `clock` gives the player's time (s)."""
        def send(at: float, record: logging.LogRecord) -> None:
            self.broadcast_log(record.levelno, f"{at:.2f} {record.levelname} {record.name}: {record.getMessage()}")

        return LogForwarder(send, clock, logging.DEBUG)

    # --- threads -----------------------------------------------------------------------

    def _serve(self, sock: socket.socket, address: str) -> None:
        s = Session(sock, address, authenticated=not self.needs_token)
        self._server.add(s)
        log.info("console session %s opened", s.address)
        s.send(f"cerberus console: {self.name}. Type help for the commands.")
        if not s.authenticated:
            s.send("token required: type  token T")
        buffer = b""
        auth_deadline = time.monotonic() + self.auth_timeout
        try:
            while self._server.running:
                try:
                    data = self._read(s, auth_deadline)
                except TimeoutError:
                    s.send(f"error: no token within {self.auth_timeout:g} s; bye")
                    log.warning("console session %s gave no token within %g s; closed", s.address, self.auth_timeout)
                    return
                if not data:
                    return
                *lines, buffer = (buffer + _strip_telnet(data)).split(b"\n")
                for raw in lines:
                    if len(raw) > MAX_LINE:
                        break
                    # Room for this line's answers first: a client that does not read them stops being read.
                    if not s.outbox.wait_for_room() or not self._line(s, raw.decode("utf-8", "replace").strip()):
                        return
                else:
                    if len(buffer) <= MAX_LINE:
                        continue
                # Not lines any more (or never were): say why and close, as the dock does at a framing fault.
                s.send(f"error: a line of more than {MAX_LINE} bytes; closing the session")
                log.warning("console session %s sent a line of more than %d bytes; closed", s.address, MAX_LINE)
                return
        finally:
            # The writer sends the last answer ("bye") before the socket closes, and the client reads it:
            # drained, not reset.
            self._server.drop(s, linger=FAREWELL_S, flush=FAREWELL_S)
            log.info("console session %s closed", s.address)

    def _read(self, s: Session, auth_deadline: float) -> bytes:
        """The client's next bytes, b"" once it is gone; TimeoutError once a session not let in is past `auth_deadline`.

        Against the deadline, not per read: each read gets the time left, and a client sending lines
        (or trickling bytes) is checked before every read.
        """
        left = None if s.authenticated else auth_deadline - time.monotonic()
        if left is not None and left <= 0:
            raise TimeoutError("no token in time")
        try:
            s.sock.settimeout(left)
            return s.sock.recv(4096)
        except TimeoutError:
            raise
        except OSError:  # includes a socket closed by stop()
            return b""

    def _line(self, s: Session, line: str) -> bool:
        """Handle one line; False ends the session."""
        if not line:
            return True
        if not s.authenticated:
            return self._authenticate(s, line)
        try:
            name, args, kwargs = parse_line(line)
        except ConsoleSyntaxError as exc:
            s.send(f"error: {exc}")
            return True
        if name in ("quit", "exit"):
            s.send("bye")
            return False
        if name == "help":
            s.send(*help_lines(self.commands.handlers, args[0] if args else kwargs.get("command")))
            return True
        if name == "log":
            s.send(self._set_log(s, args[0] if args else kwargs.get("level", "")))
            return True
        if name == "token":
            s.send("ok: already let in")
            return True
        key = None
        if name in ("get", "set"):
            try:
                name, args, key = parameters_command(name, args, kwargs, self.commands.handlers)
            except ConsoleSyntaxError as exc:
                s.send(f"error: {exc}")
                return True
            if not name:
                modules = parameter_modules(self.commands.handlers)
                s.send(f"ok: modules with parameters: {', '.join(modules) or 'none'}")
                return True
        handler = self.commands.handlers.get(name)
        if handler is None:
            s.send(f"error: unknown command {quote(name)}; type help for the commands")
            return True
        try:
            call = bind_positional(handler, name, args, kwargs)
        except ConsoleSyntaxError as exc:
            s.send(f"error: {exc}")
            return True
        command = Command(next(self._ids), name, call)
        if key is not None:
            s.show_key[command.id] = key
        s.expect(command.id)
        busy = self._server.inbox.offer(s, command)
        if busy is not None:
            self.reply(s, busy)
        # One line at a time: answers come in the order the lines were typed.
        if not s.answered.wait(self.command_timeout) and s.claim(None):
            s.send(f"error: no answer within {self.command_timeout:g} s (is the player's loop stalled?)")
        else:
            s.answered.wait(self.command_timeout)  # the reply claimed it: it is printing the answer now
        return True

    def _authenticate(self, s: Session, line: str) -> bool:
        word, _, given = line.partition(" ")
        given = given.strip()
        if word != "token" or not given:
            s.send("error: token required first: type  token T")
            return True
        now = time.monotonic()
        with self._lock:
            ticket = self._tickets.pop(given, None)
        shared = self.token is not None and secrets.compare_digest(given, self.token)
        if (ticket is not None and ticket > now) or shared:
            s.authenticated = True
            s.send("ok: let in")
            return True
        s.send("error: wrong token; bye")
        log.warning("console session %s gave a wrong token", s.address)
        return False

    def _set_log(self, s: Session, level: Any) -> str:
        word = str(level).upper()
        if word == "OFF":
            s.log_level = None
            return "ok: log lines off"
        if word == "ON":
            word = "INFO"
        if word not in LEVELS:
            return f"error: log takes on, off or one of {', '.join(LEVELS)}"
        s.log_level = getattr(logging, word)
        return f"ok: log lines from {word}"
