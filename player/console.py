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

Arguments are `key=value` (or positional, in the command's order); values are typed:
`12` int, `0.5` float, `true`/`false`, `none`, `[1,2]` a list, `"a b"` or `'a b'` text,
anything else text. Commands run on the Core's thread through the same CommandTable as
the dock's (the Core takes them with the dock's), so the console can do what a station can.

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

`get M` and `set M ...` are the commands `get_M_params` and `set_M_params` a module
registers (the motion engine's `get_walk_params`, for instance): a module gets console
get/set by naming its commands so.
"""

from __future__ import annotations

import inspect
import itertools
import json
import logging
import re
import secrets
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

from player.commands import CommandTable
from player.tcp_server import CommandInbox, Outbox, TcpServer
from protocol.errors import quote
from protocol.framing import close_draining
from protocol.messages import Command, CommandResult

log = logging.getLogger("player.console")

MAX_LINE = 4096  # bytes: a longer line ends the session
MAX_CLIENTS = 8
CLIENT_QUEUE = 2000  # log lines waiting for a slow client before the oldest are dropped
FAREWELL_S = 1.0  # s the writer has to send a session's last lines, and the client to read them
AUTH_TIMEOUT = 10.0  # s a session that needs a token has to give it
COMMAND_TIMEOUT = 10.0  # s to wait for the Core to answer a command before saying so
TICKET_SECONDS = 60.0  # how long a ticket from the `console` command stays valid
BUILTINS = {
    "help": "help [COMMAND]: the commands, or one command's arguments",
    "get": "get [MODULE [KEY]]: a module's parameters (its get_MODULE_params command); no MODULE: which have some",
    "set": "set MODULE key=value ...: change a module's parameters (its set_MODULE_params command)",
    "log": "log on|off|DEBUG|INFO|WARNING|ERROR: this session's log lines (on: INFO)",
    "quit": "quit: close this session (also: exit)",
}
LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")
_TOKEN = re.compile(
    r"""\s*(?:(?P<key>[A-Za-z_][A-Za-z0-9_.]*)=)?(?:"(?P<dq>(?:[^"\\]|\\.)*)"|'(?P<sq>[^']*)'|(?P<bare>[^\s"']+))"""
)
_PARAMS = re.compile(r"(get|set)_(?P<module>\w+)_params")
_INT = re.compile(r"[+-]?\d+")
_FLOAT = re.compile(r"[+-]?(\d+\.\d*|\.\d+|\d+)([eE][+-]?\d+)?")


class ConsoleSyntaxError(ValueError):
    """A console line cannot be parsed; the text says where."""


def parse_value(text: str) -> Any:
    """A typed value from an unquoted token: int, float, bool, None, JSON list or map, else the text itself."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    if _INT.fullmatch(text):
        return int(text)
    if _FLOAT.fullmatch(text):
        return float(text)
    if text[:1] in "[{":
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConsoleSyntaxError(f"{text!r} is not a valid list or map: {exc.msg}") from None
    return text


def parse_line(line: str) -> tuple[str, list[Any], dict[str, Any]]:
    """(command name, positional values, keyword values) of a console line; ConsoleSyntaxError if malformed."""
    pos, tokens = 0, []
    line = line.rstrip()
    while pos < len(line):
        found = _TOKEN.match(line, pos)
        if found is None or found.end() == pos:
            raise ConsoleSyntaxError(f"cannot read column {pos + 1}: {line[pos:pos + 20]!r} (unclosed quote?)")
        if found["dq"] is not None:
            value: Any = re.sub(r"\\(.)", r"\1", found["dq"])
        elif found["sq"] is not None:
            value = found["sq"]
        else:
            value = parse_value(found["bare"])
        tokens.append((found["key"], value))
        pos = found.end()
        while pos < len(line) and line[pos].isspace():
            pos += 1
    if not tokens:
        return "", [], {}
    key, name = tokens[0]
    if key is not None or not isinstance(name, str):
        raise ConsoleSyntaxError("a line starts with a command name")
    args: list[Any] = []
    kwargs: dict[str, Any] = {}
    for key, value in tokens[1:]:
        if key is None:
            if kwargs:
                raise ConsoleSyntaxError(f"positional value {value!r} after key=value arguments")
            args.append(value)
        elif key in kwargs:
            raise ConsoleSyntaxError(f"{key} is given twice")
        else:
            kwargs[key] = value
    return name, args, kwargs


def bind_positional(handler: Callable[..., Any], name: str, args: list[Any], kwargs: dict[str, Any]) -> dict[str, Any]:
    """Keyword arguments for `handler` from positional and keyword values (positional in its parameter order)."""
    if not args:
        return kwargs
    params = [
        p.name
        for p in inspect.signature(handler).parameters.values()
        if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    ]
    free = [p for p in params if p not in kwargs]
    if len(args) > len(free):
        raise ConsoleSyntaxError(f"{name} takes {', '.join(params) or 'no arguments'}; got {len(args)} positional")
    return {**dict(zip(free, args)), **kwargs}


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


def format_value(value: Any, indent: str = "  ") -> list[str]:
    """A command's value as text lines (maps one key a line, lists one item a line)."""
    if value is None:
        return []
    if isinstance(value, dict):
        lines = []
        for key, item in value.items():
            if isinstance(item, (dict, list)) and item:
                lines.append(f"{indent}{key}:")
                lines += format_value(item, indent + "  ")
            else:
                lines.append(f"{indent}{key}: {_short(item)}")
        return lines
    if isinstance(value, list):
        return [f"{indent}{item if isinstance(item, str) else _short(item)}" for item in value]
    return [f"{indent}{line}" for line in str(value).splitlines()]


def _short(item: Any) -> str:
    """A value for people: text quoted, floats to 6 significant digits."""
    if isinstance(item, str):
        return repr(item)
    if isinstance(item, float):
        return f"{item:.6g}"
    return str(item)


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

    def flush(self, timeout: float) -> bool:
        """Wait until every queued line is sent (or `timeout` s); whether they were."""
        return self.outbox.flush(timeout)

    def close(self, linger: float = 0.0) -> None:
        """Close the session once (the first caller wins: its reader, its writer after a failed send, `stop`).

        `linger` > 0 from its reader only: drain what the client still sends before closing, so that the
        last line (why it is closed) is not lost to a reset.
        """
        if not self.outbox.close():
            return
        self.answered.set()  # nobody waits for an answer on a closed session
        close_draining(self.sock, linger)


class Console:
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
        self._server = TcpServer(
            "console", self._serve, host=host, port=port, token=token, max_connections=MAX_CLIENTS,
            refusal=lambda: f"console busy: {MAX_CLIENTS} sessions already\r\n".encode(), backlog=MAX_CLIENTS,
        )  # fmt: skip
        self.commands = commands
        self.host, self.token, self.name = host, token, name
        self.command_timeout = command_timeout
        self.auth_timeout = auth_timeout
        self._sessions: list[Session] = []
        self._lock = threading.Lock()
        self._inbox: CommandInbox[Session] = CommandInbox("console")
        self._ids = itertools.count(1)
        self._tickets: dict[str, float] = {}  # one-time ticket -> expiry (monotonic s)

    # --- lifecycle ---------------------------------------------------------------

    def start(self) -> Console:
        """Bind and accept sessions."""
        self._server.start()
        return self

    @property
    def port(self) -> int:
        """The port actually bound."""
        return self._server.port

    @property
    def needs_token(self) -> bool:
        return self.token is not None

    def stop(self) -> None:
        """Close every session and the server; safe to call twice."""
        self._server.close()
        with self._lock:
            sessions = list(self._sessions)
        for s in sessions:
            s.close()
        self._server.join()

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

    def take_commands(self) -> list[tuple[Session, Command]]:
        """Commands typed since the last call, oldest first."""
        return self._inbox.take()

    @property
    def refused(self) -> int:
        """Commands refused (answered busy) because the inbox was full, over the console's life."""
        return self._inbox.refused

    def reply(self, session: Session, result: CommandResult) -> None:
        """Print a command's result in the session that typed it, if that session still waits for it."""
        if not session.claim(result.id):
            session.show_key.pop(result.id, None)
            log.warning("console session %s: late answer to command %d dropped (%s)", session.address, result.id,
                        "ok" if result.ok else "error")  # fmt: skip
            return
        head = f"{'ok' if result.ok else 'error'}: {result.text}" if result.text else ("ok" if result.ok else "error")
        value = result.value
        key = session.show_key.pop(result.id, None)
        if key == "" and result.ok and isinstance(value, dict) and isinstance(value.get("values"), dict):
            value = value["values"]  # `get MODULE`: the values, not their specs
        elif key and result.ok:
            value = _pick(value, key)
            if value is _MISSING:
                head, value = f"error: no parameter {key!r}; type get and the module name for the list", None
            else:
                head, value = f"ok: {key} = {value!r}", None
        session.send(head, *format_value(value))
        session.answered.set()

    def broadcast_log(self, level: int, line: str) -> None:
        """Send a log line to every session that wants this level."""
        with self._lock:
            sessions = list(self._sessions)
        for s in sessions:
            if s.authenticated and s.log_level is not None and level >= s.log_level:
                s.send_log(line)

    def log_handler(self, clock: Callable[[], float]) -> logging.Handler:
        """A logging handler that streams records to the sessions; `clock` gives the player's time (s)."""
        return ConsoleLogHandler(self, clock)

    # --- threads -----------------------------------------------------------------------

    def _serve(self, sock: socket.socket, address: str) -> None:
        s = Session(sock, address, authenticated=not self.needs_token)
        with self._lock:
            self._sessions.append(s)
        self._server.spawn(self._write_loop, f"console-writer-{address}", s)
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
            with self._lock:
                if s in self._sessions:
                    self._sessions.remove(s)
            s.flush(FAREWELL_S)  # let the writer send the last answer ("bye") before the socket closes
            s.close(FAREWELL_S)  # and the client read it: drained, not reset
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
            s.send(*self._help(args[0] if args else kwargs.get("command")))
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
                name, args, key = self._parameters_command(name, args, kwargs)
            except ConsoleSyntaxError as exc:
                s.send(f"error: {exc}")
                return True
            if not name:
                modules = self.parameter_modules()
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
        busy = self._inbox.offer(s, command)
        if busy is not None:
            self.reply(s, busy)
        # One line at a time: answers come in the order the lines were typed.
        if not s.answered.wait(self.command_timeout) and s.claim(None):
            s.send(f"error: no answer within {self.command_timeout:g} s (is the player's loop stalled?)")
        else:
            s.answered.wait(self.command_timeout)  # the reply claimed it: it is printing the answer now
        return True

    def parameter_modules(self) -> list[str]:
        """Modules whose parameters `get` reads (they register get_MODULE_params)."""
        found = (_PARAMS.fullmatch(name) for name in self.commands.handlers)
        return sorted({m["module"] for m in found if m and m[1] == "get"})

    def _parameters_command(self, verb: str, args: list[Any], kwargs: dict[str, Any]) -> tuple[str, list[Any], Any]:
        """`get M [KEY]` / `set M k=v` as (command name, positional values, key to show)."""
        if not args:
            if verb == "set" or kwargs:
                modules = ", ".join(self.parameter_modules()) or "none"
                raise ConsoleSyntaxError(f"{verb} MODULE ...: name the module first ({modules})")
            return "", [], None
        module, rest = str(args[0]), args[1:]
        command = f"{verb}_{module}_params"
        if command not in self.commands.handlers:
            modules = ", ".join(self.parameter_modules()) or "none"
            raise ConsoleSyntaxError(f"module {module!r} has no parameters to {verb}; these do: {modules}")
        if verb == "get":
            if len(rest) > 1 or kwargs:
                raise ConsoleSyntaxError("get MODULE [KEY]")
            return command, [], (str(rest[0]) if rest else "")
        if rest:
            raise ConsoleSyntaxError(f"set {module}: give key=value pairs")
        return command, [], None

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

    def _help(self, command: Any = None) -> list[str]:
        handlers = self.commands.handlers
        if command:
            if command in BUILTINS:
                return [BUILTINS[command]]
            handler = handlers.get(command)
            if handler is None:
                return [f"error: unknown command {command!r}; type help for the commands"]
            doc = (inspect.getdoc(handler) or "").strip()
            return [f"{command}{_signature(handler)}", *(f"  {line}" for line in doc.splitlines())]
        lines = ["commands (arguments as key=value, or positional in this order):"]
        for name, handler in handlers.items():
            doc = (inspect.getdoc(handler) or "").strip().splitlines()
            lines.append(f"  {name}{_signature(handler)}  -  {doc[0] if doc else ''}")
        lines += [f"  {text}" for text in BUILTINS.values()]
        return lines

    def _write_loop(self, s: Session) -> None:
        try:
            s.outbox.run(s.write)
        except Exception:  # a bug, not the client: say so; the session is closed all the same
            log.exception("console session %s: its writer failed; closing the session", s.address)
        finally:
            s.close()  # the send failed, or the session is closed already (then this does nothing)


_MISSING = object()


def _pick(value: Any, key: str) -> Any:
    """`value[key]`, looking one level down into a "values" map (get_walk_params returns values with specs)."""
    if isinstance(value, dict):
        if key in value:
            return value[key]
        inner = value.get("values")
        if isinstance(inner, dict) and key in inner:
            return inner[key]
    return _MISSING


def _signature(handler: Callable[..., Any]) -> str:
    parts = []
    for p in inspect.signature(handler).parameters.values():
        if p.kind is p.VAR_KEYWORD:
            parts.append("key=value ...")
        elif p.default is p.empty:
            parts.append(p.name)
        else:
            parts.append(f"[{p.name}={p.default!r}]")
    return (" " + " ".join(parts)) if parts else ""


class ConsoleLogHandler(logging.Handler):
    """Streams the player's log records to the console sessions (never blocks, never raises)."""

    def __init__(self, console: Console, clock: Callable[[], float]) -> None:
        super().__init__(logging.DEBUG)
        self.console = console
        self.clock = clock

    def emit(self, record: logging.LogRecord) -> None:
        try:
            line = f"{self.clock():.2f} {record.levelname} {record.name}: {record.getMessage()}"
            self.console.broadcast_log(record.levelno, line)
        except Exception:
            self.handleError(record)
