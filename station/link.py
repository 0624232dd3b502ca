"""PlayerLink: the station's TCP link to one player's Dock.

A background thread connects, does the handshake, subscribes to the wanted
streams, receives messages and hands each one to the handlers registered for
its type. When the player vanishes (process killed, restarted, refused the
handshake, sent a stream that is not frames) the thread reports why in the link
state and tries again with a growing backoff; nothing a player sends can end the
thread. As the dock does: a framing fault closes the link, after telling the player
why in an Error (and draining what the player still sends, so that no reset destroys
it); a well-framed message that does not decode is answered with an Error and skipped.
An Error's text, and a logged one, is clipped: what a player sent is quoted, never
echoed whole.

Handlers run on the link's receive thread, one message at a time, so they must
be quick (store the message, or push it to a viser handle). A slow handler
delays reading; the player then drops frames for this station, it never slows
down (DESIGN.md, Wire and files).
"""

from __future__ import annotations

import itertools
import logging
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from protocol.codec import Envelope
from protocol.errors import QUOTE_CHARS, ProtocolError, clip
from protocol.framing import Connection, ConnectionClosed, FramingError
from protocol.messages import Command, CommandResult, Error, Subscribe, Welcome
from protocol.schema import Message
from protocol.throttle import worth_logging

log = logging.getLogger(__name__)

CONNECTING = "connecting"
CONNECTED = "connected"
DISCONNECTED = "disconnected"

FAREWELL_S = 1.0  # s the player has to read the Error that closes a link

MessageHandler = Callable[[Message], None]
EnvelopeHandler = Callable[[Envelope, float], None]


class LinkError(RuntimeError):
    """A command could not be sent or answered (not connected, connection lost)."""


class CommandTimeout(LinkError, TimeoutError):
    """The player did not answer a command in time."""


@dataclass(frozen=True)
class LinkState:
    """Where the link is: `phase` is connecting, connected or disconnected (with a `reason`)."""

    phase: str
    reason: str = ""
    welcome: Welcome | None = None  # the player's Welcome while connected
    since: float = field(default_factory=time.monotonic)  # monotonic time of the change

    @property
    def connected(self) -> bool:
        return self.phase == CONNECTED

    def __str__(self) -> str:
        return f"{self.phase}: {self.reason}" if self.reason else self.phase


@dataclass
class _Pending:
    """A command waiting for its CommandResult."""

    done: threading.Event = field(default_factory=threading.Event)
    result: CommandResult | None = None
    failure: str = ""


class PlayerLink:
    """A self-reconnecting link to a player's Dock, dispatching received messages by type.

    Typical use::

        link = PlayerLink("127.0.0.1", 54000, streams={"camera_image": 30.0})
        link.add_handler("camera_image", show_image)
        link.on_state(print)
        link.start()
        result = link.command("ping")
        link.stop()
    """

    #: Backoff between connection attempts: first delay, growth factor, ceiling (s).
    BACKOFF_FIRST = 0.2
    BACKOFF_FACTOR = 2.0
    BACKOFF_MAX = 2.0

    def __init__(
        self,
        host: str,
        port: int,
        streams: Mapping[str, float] | None = None,
        token: str | None = None,
        name: str = "station",
        connect_timeout: float = 2.0,
        idle_timeout: float = 5.0,
    ) -> None:
        """`streams` maps stream names to maximum rates (Hz); `idle_timeout` is how long
        a silent player is tolerated before a ping, and as long again before giving up."""
        self.host = host
        self.port = port
        self.token = token
        self.name = name
        self.connect_timeout = connect_timeout
        self.idle_timeout = idle_timeout
        self._lock = threading.Lock()  # guards everything below that the thread and callers share
        self._streams: dict[str, float] = dict(streams or {})
        self._handlers: dict[str, list[MessageHandler]] = {}
        self._envelope_handlers: list[EnvelopeHandler] = []
        self._state_callbacks: list[Callable[[LinkState], None]] = []
        self._state = LinkState(DISCONNECTED, "not started")
        self._conn: Connection | None = None  # from connect to loss (commands need a Welcome too: see _live)
        self._live: tuple[Connection, Welcome] | None = None  # after the handshake
        self._subscribe_lock = threading.Lock()  # one Subscribe at a time, so the last one sent is the latest
        self._pending: dict[int, _Pending] = {}
        self._ids = itertools.count(1)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.handler_errors = 0  # exceptions raised by handlers (logged, then ignored)
        self.malformed = 0  # messages from the player that did not decode (answered, logged, skipped)
        self.received = 0  # messages received over all connections

    # --- registration ------------------------------------------------------------

    def add_handler(self, message_type: str, handler: MessageHandler) -> None:
        """Call `handler(message)` for every received message of `message_type`."""
        with self._lock:
            self._handlers.setdefault(message_type, []).append(handler)

    def add_envelope_handler(self, handler: EnvelopeHandler) -> None:
        """Call `handler(envelope, received_wall_time)` for every message (recorders, benchmarks)."""
        with self._lock:
            self._envelope_handlers.append(handler)

    def on_state(self, callback: Callable[[LinkState], None]) -> None:
        """Call `callback(state)` on every state change (on the link's thread); once now with the current state."""
        with self._lock:
            self._state_callbacks.append(callback)
            state = self._state
        self._call_state_callback(callback, state)

    def subscribe(self, streams: Mapping[str, float]) -> None:
        """Change stream rates (Hz; <= 0 unsubscribes); sent now if connected, and after every reconnect."""
        with self._lock:
            self._streams.update(streams)
        try:
            self._send_subscription()
        except OSError:
            pass  # the connection is going down; the next session subscribes again

    # --- state -----------------------------------------------------------------------

    @property
    def state(self) -> LinkState:
        """The current state (immutable snapshot)."""
        with self._lock:
            return self._state

    @property
    def welcome(self) -> Welcome | None:
        """The Welcome of the current connection, None while not connected."""
        return self.state.welcome

    def wait_connected(self, timeout: float) -> bool:
        """Block until connected or `timeout` (s) passes; True if connected."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.state.connected:
                return True
            if self._stop.wait(0.02):
                break
        return self.state.connected

    @property
    def running(self) -> bool:
        """Whether the link's thread is alive (it is from start() to stop(), whatever the player does)."""
        return self._thread is not None and self._thread.is_alive()

    # --- life cycle --------------------------------------------------------------------

    def start(self) -> PlayerLink:
        """Start the background thread (once)."""
        if self._thread is not None:
            raise RuntimeError("PlayerLink.start() called twice")
        self._thread = threading.Thread(target=self._run, name=f"player-link-{self.host}:{self.port}", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout: float = 5.0) -> None:
        """Close the connection and end the thread; safe to call twice."""
        self._stop.set()
        with self._lock:
            conn = self._conn
        if conn is not None:
            conn.close()  # shutdown() wakes the thread blocked in recv
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout)
        self._set_state(LinkState(DISCONNECTED, "stopped"))

    def __enter__(self) -> PlayerLink:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # --- commands ------------------------------------------------------------------------

    def command(self, name: str, args: dict[str, Any] | None = None, timeout: float = 2.0) -> CommandResult:
        """Send Command `name` and wait for its CommandResult (returned even when not ok).

        Raises LinkError when not connected or the connection drops before the
        answer, CommandTimeout when no answer comes within `timeout` seconds.
        """
        with self._lock:
            conn = self._conn
            state = self._state
            if conn is None or not state.connected:
                raise LinkError(f"command {name!r} not sent: link is {state}")
            command_id = next(self._ids)
            pending = self._pending[command_id] = _Pending()
        try:
            try:
                conn.send(Command(command_id, name, dict(args or {})))
            except OSError as exc:
                raise LinkError(f"command {name!r} not sent: {exc}") from None
            answered = pending.done.wait(timeout)
        finally:
            with self._lock:
                self._pending.pop(command_id, None)
        if not answered:
            raise CommandTimeout(f"command {name!r} (id {command_id}) got no answer within {timeout:g} s")
        if pending.result is None:
            raise LinkError(f"command {name!r} (id {command_id}) lost: {pending.failure}")
        return pending.result

    # --- the thread -------------------------------------------------------------------------

    def _run(self) -> None:
        delay = self.BACKOFF_FIRST
        self._set_state(LinkState(CONNECTING))
        while not self._stop.is_set():
            reason, was_connected = self._session()
            if self._stop.is_set():
                break
            if was_connected:  # a working session ended: start the backoff afresh
                delay = self.BACKOFF_FIRST
            # Stay "disconnected: reason" while retrying, so a persistent fault (a wrong token)
            # reads steadily instead of flickering between connecting and disconnected.
            self._set_state(LinkState(DISCONNECTED, reason))
            if self._stop.wait(delay):
                break
            delay = min(self.BACKOFF_MAX, delay * self.BACKOFF_FACTOR)

    def _session(self) -> tuple[str, bool]:
        """One connection from connect to loss: why it ended, and whether it had got as far as connected."""
        try:
            conn = Connection.connect(self.host, self.port, timeout=self.connect_timeout)
        except OSError as exc:
            return f"cannot connect to {self.host}:{self.port}: {exc.strerror or exc}", False
        with self._lock:
            if self._stop.is_set():
                conn.close()
                return "stopped", False
            self._conn = conn
        connected = False
        linger = 0.0  # s to drain before closing: only after telling the player why
        try:
            reply = conn.client_handshake("station", self.name, self.token, timeout=self.connect_timeout)
            if not isinstance(reply, Welcome):
                raise ProtocolError(f"handshake: expected welcome, got {reply.TYPE}")
            with self._lock:
                self._live = (conn, reply)
            self._send_subscription()
            self._set_state(LinkState(CONNECTED, welcome=reply))
            connected = True
            self._receive_loop(conn)
            reason = "stopped"
        except ConnectionClosed as exc:
            reason = f"connection lost: {exc}" if connected else f"player closed the connection during handshake: {exc}"
        except TimeoutError as exc:
            reason = f"player silent: {exc}" if connected else "no answer to the handshake"
        except FramingError as exc:
            reason = f"protocol error: {exc}"
            self._tell(conn, Error("framing", f"{exc}; closing the link"))
            linger = FAREWELL_S
        except ProtocolError as exc:
            reason = f"protocol error: {exc}"
        except OSError as exc:
            reason = f"connection lost: {exc.strerror or exc}"
        finally:
            with self._lock:
                self._conn = self._live = None
                pending, self._pending = self._pending, {}
            conn.close(linger)
            for p in pending.values():
                p.failure = "connection lost"
                p.done.set()
        if self._stop.is_set():
            return "stopped", connected
        log.info("link to %s:%d: %s", self.host, self.port, reason)
        return reason, connected

    def _receive_loop(self, conn: Connection) -> None:
        last_message = time.monotonic()
        pinged = False
        while not self._stop.is_set():
            try:
                envelope = conn.receive(timeout=min(1.0, self.idle_timeout))
            except FramingError:
                raise  # the stream is out of step: the session ends
            except ProtocolError as exc:
                # One message that does not decode: say so, skip it, and read on.
                self.malformed += 1
                if worth_logging(self.malformed):
                    log.warning(
                        "player %s:%d sent a malformed message (%d so far): %s",
                        self.host,
                        self.port,
                        self.malformed,
                        exc,
                    )
                self._tell(conn, Error("malformed", str(exc)))
                continue
            except TimeoutError:
                silent = time.monotonic() - last_message
                if silent > 2 * self.idle_timeout:
                    raise TimeoutError(f"no message for {silent:.1f} s") from None
                if silent > self.idle_timeout and not pinged:
                    # A player with no subscribed stream may just be quiet: ask before giving up.
                    conn.send(Command(next(self._ids), "ping", {}))
                    pinged = True
                continue
            last_message, pinged = time.monotonic(), False
            self._dispatch(envelope, time.time())

    def _dispatch(self, envelope: Envelope, received: float) -> None:
        msg = envelope.message
        self.received += 1
        if isinstance(msg, CommandResult):
            with self._lock:
                pending = self._pending.get(msg.id)
            if pending is not None:
                pending.result = msg
                pending.done.set()
        elif isinstance(msg, Error):
            log.warning(
                "player %s:%d refused something: %s: %s",
                self.host,
                self.port,
                clip(msg.code, QUOTE_CHARS),
                clip(msg.text),
            )
        with self._lock:
            handlers = list(self._handlers.get(msg.TYPE, ()))
            envelope_handlers = list(self._envelope_handlers)
        for envelope_handler in envelope_handlers:
            self._call(envelope_handler, envelope, received)
        for handler in handlers:
            self._call(handler, msg)

    def _call(self, fn: Callable[..., None], *args: Any) -> None:
        # A handler's bug must not end the link: log it and go on with the next message.
        try:
            fn(*args)
        except Exception:
            self.handler_errors += 1
            if worth_logging(self.handler_errors):  # no log flood at 30 Hz
                log.exception("station handler %r failed (%d failures so far)", fn, self.handler_errors)

    def _tell(self, conn: Connection, error: Error) -> None:
        """Send `error`, its text clipped, to the player if the link still takes it (a refusal is worth a try,
        not a hang)."""
        try:
            conn.send(Error(error.code, clip(error.text)))
        except (OSError, ProtocolError):
            pass

    def _send_subscription(self) -> None:
        """Send the whole subscription (the streams the player offers) on the live connection, if any."""
        with self._subscribe_lock:
            with self._lock:
                live, streams = self._live, dict(self._streams)
            if live is None:
                return  # not connected: the next session subscribes
            conn, welcome = live
            offered = {name: rate for name, rate in streams.items() if name in welcome.streams}
            missing = sorted(set(streams) - set(offered))
            if missing:
                log.warning("player %s does not offer stream(s) %s", welcome.name, ", ".join(missing))
            if offered:
                conn.send(Subscribe(offered))

    def _set_state(self, state: LinkState) -> None:
        with self._lock:
            if str(state) == str(self._state) and state.welcome is self._state.welcome:
                return
            self._state = state
            callbacks = list(self._state_callbacks)
        for callback in callbacks:
            self._call_state_callback(callback, state)

    def _call_state_callback(self, callback: Callable[[LinkState], None], state: LinkState) -> None:
        try:
            callback(state)
        except Exception:
            log.exception("link state callback %r failed", callback)
