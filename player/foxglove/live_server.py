"""`cerberus-player --foxglove-port N`: the player's streams live over Foxglove's WebSocket protocol.

`FoxgloveServer` is one of the Core's sinks (player.outlets): it advertises every channel of the player's
conversions (player.foxglove.conversions; the composition root adds the truth's) and says it `wants` a stream
only while a Foxglove client subscribes to one of that stream's channels, so the Core makes no message for an
unwatched server, and nothing is converted or encoded. Wanted messages are queued (at most QUEUE_LENGTH; more
are dropped and counted, as a slow station loses frames) and converted on the server's own thread, only the
conversions writing to a watched topic. The Core's loop pays one queue put per message, but that thread is in
the player's process and holds the GIL while it converts, so a client watching every channel does slow the
player: in tests/bench/foxglove_export.py (a real player, wall clock, watched and unwatched phases of one run,
load average about 7 on 2 cores) the whole frame took 1.3x as long (22 -> 29 ms) and the Core's median time
2.4x (2.5 -> 6.2 ms).

Safety (DESIGN.md, Safety defaults): it listens on 127.0.0.1 by default. Foxglove's WebSocket protocol has no
place for the project's shared token (the client sends no credentials, and the SDK's server shows us no
request), so an address beyond loopback is refused with a ValueError naming why. Bad input from a client
(junk, unknown channels, messages it may not send) is answered and ignored by the SDK and counted here, in
`bad_input`, from the SDK's own reports of it; the SDK's per-message complaints stay out of the player's log,
which gets a line at the 1st, 2nd, 4th, ... one.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Iterable

import foxglove
from foxglove.messages import SceneUpdate
from foxglove.websocket import ChannelView, ServerListener

from player.foxglove.conversions import JSON_STREAMS, robot_conversions
from player.foxglove.converter import Converter, FoxgloveChannels
from protocol.foxglove_conversion import Conversion
from protocol.foxglove_scene import FIELD_TOPIC, field_scene
from protocol.log_writer import Stamper
from protocol.schema import Message
from protocol.tcp_server import is_loopback
from protocol.throttle import worth_logging

log = logging.getLogger("player.foxglove")

DEFAULT_PORT = 8765  # Foxglove's own default WebSocket port
QUEUE_LENGTH = 64  # messages waiting for the server's thread (about two camera frames' monitors)
CLIENT_BACKLOG = 64  # messages the SDK holds for a slow client, oldest dropped (its default, 1024, is 100 MB of images)
FIELD_PERIOD = 1.0  # s of wall time between two drawings of the field while a client watches it
SDK_CLIENT_LOGGER = "foxglove.websocket.connected_client"  # where the SDK reports a client's bad messages
#: The SDK's reports (on SDK_CLIENT_LOGGER, warning or worse) of a client's bad input: junk, a message of an unknown
#: op or binary opcode ("Invalid message from ..."), a subscription to a channel that does not exist, data on a
#: channel it did not advertise. Its other reports (a client gone without closing, on a child logger) are not.
BAD_INPUT_REPORTS = ("Invalid message from", "attempted to subscribe to unknown channel", "for unknown channel")
STOP_WAIT = 5.0  # s, the most stop() waits for the server's thread to finish the message it converts
_STOP = object()


class _BadInputFilter(logging.Filter):
    """On the SDK's client logger: counts its reports of a client's bad input and keeps them out of the player's
    log (a line per junk message would flood it); its other records pass on as usual."""

    def __init__(self, server: FoxgloveServer) -> None:
        super().__init__()
        self.server = server

    def filter(self, record: logging.LogRecord) -> bool:
        text = record.getMessage()
        if record.levelno >= logging.WARNING and any(report in text for report in BAD_INPUT_REPORTS):
            self.server.count_bad_input(text)
            return False
        return True


class _Listener(ServerListener):
    """The SDK's callbacks: subscriptions (what is watched); a client's own channels and data are not accepted
    (no ClientPublish), and counted."""

    def __init__(self, server: FoxgloveServer) -> None:
        self.server = server

    def on_subscribe(self, client: object, channel: ChannelView) -> None:
        self.server.watch(channel.topic, +1)

    def on_unsubscribe(self, client: object, channel: ChannelView) -> None:
        self.server.watch(channel.topic, -1)

    def on_client_advertise(self, client: object, channel: object) -> None:
        self.server.count_bad_input("a client advertised a channel (this server takes no client data)")

    def on_message_data(self, client: object, client_channel_id: int, data: bytes) -> None:
        self.server.count_bad_input("a client sent data (this server takes no client data)")


class FoxgloveServer:
    """The player's streams as Foxglove channels over a WebSocket server (a Sink of the Core's outlets)."""

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        *,
        name: str = "cerberus player",
        conversions: Iterable[Conversion] = (),
        queue_length: int = QUEUE_LENGTH,
    ) -> None:
        """`conversions`: more than the player's own (the composition root's truth); `port` 0: a free one.
        ValueError if `host` is beyond loopback (the module docstring says why)."""
        if not is_loopback(host):
            raise ValueError(
                f"Foxglove server on {host}: Foxglove's WebSocket protocol cannot carry the shared token that "
                f"listening beyond loopback requires, so it listens on loopback only (127.0.0.1, ::1)"
            )
        self.host, self.port, self.name = host, port, name
        self.converter = Converter([*robot_conversions(), *conversions], json_types=JSON_STREAMS)
        self.context = foxglove.Context()
        self.channels = FoxgloveChannels(self.context, {FIELD_TOPIC: SceneUpdate, **self.converter.topics})
        self._topics = {kind: self.converter.topics_of(kind) for kind in self.converter.types}  # stream -> topics
        self._queue: queue.Queue[object] = queue.Queue(queue_length)
        self._lock = threading.Lock()
        self._watched: dict[str, int] = {}  # topic -> subscriptions to it, from the SDK's callbacks
        self.bad_input = 0  # a client's messages the SDK refused, and client data offered
        self.dropped = 0  # messages dropped with the queue full
        self.failed = 0  # messages that could not be converted (bad data from a module)
        self.sent = 0  # Foxglove messages logged
        self._server: foxglove.WebSocketServer | None = None
        self._thread: threading.Thread | None = None
        self._stopping = threading.Event()
        self._filter = _BadInputFilter(self)

    @property
    def url(self) -> str:
        """The server's WebSocket address (an IPv6 host in brackets)."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

    # --- a Sink of the Core's outlets -------------------------------------------------------------

    def wants(self, stream: str) -> bool:
        """Whether a client subscribes to any channel that `stream`'s messages are converted to (Python alone:
        a dict look-up when nothing is watched, the Core asks it for each stream of each frame)."""
        watched = self._watched
        if not watched:
            return False
        return any(topic in watched for topic in self._topics.get(stream, ()))

    def watch(self, topic: str, change: int) -> None:
        """Count a client's subscription to `topic` (+1) or its end (-1: unsubscribed, or the client left)."""
        with self._lock:
            count = self._watched.get(topic, 0) + change
            watched = dict(self._watched)  # a new dict: `wants` reads it on the Core's thread without the lock
            if count > 0:
                watched[topic] = count
            else:
                watched.pop(topic, None)
            self._watched = watched

    def publish(self, msg: Message) -> None:
        """Queue `msg` for the server's thread; never blocks: with the queue full it is dropped and counted."""
        try:
            self._queue.put_nowait(msg)
        except queue.Full:
            with self._lock:
                self.dropped += 1

    # --- running ---------------------------------------------------------------------------------

    def start(self) -> None:
        """Listen (OSError if the port is taken) and start converting."""
        sdk_log = logging.getLogger(SDK_CLIENT_LOGGER)
        sdk_log.addFilter(self._filter)
        try:
            self._server = foxglove.start_server(
                name=self.name,
                host=self.host,
                port=self.port,
                context=self.context,
                server_listener=_Listener(self),
                message_backlog_size=CLIENT_BACKLOG,
            )
        except Exception as exc:
            sdk_log.removeFilter(self._filter)
            raise OSError(f"Foxglove server on {self.host}:{self.port}: {exc}") from None
        self.port = self._server.port
        self._thread = threading.Thread(target=self._run, name="foxglove-server", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the server and its thread; safe to call twice. Never blocks for long: the thread is told by an
        event (and woken by a stop mark if the queue has room), and waited for at most STOP_WAIT."""
        server, self._server = self._server, None
        if server is None:
            return
        self._stopping.set()
        try:
            self._queue.put_nowait(_STOP)
        except queue.Full:  # the thread takes a message at once and then sees the event
            pass
        if self._thread is not None:
            self._thread.join(STOP_WAIT)
            if self._thread.is_alive():
                log.warning("Foxglove server: its thread did not stop within %.0f s (a conversion hangs)", STOP_WAIT)
        server.stop()
        self._watched = {}  # a stopped server wants nothing
        logging.getLogger(SDK_CLIENT_LOGGER).removeFilter(self._filter)

    def count_bad_input(self, why: str) -> None:
        """Count one bad input from a client (ignored); a log line at the 1st, 2nd, 4th, ... one."""
        with self._lock:
            self.bad_input += 1
            count = self.bad_input
        if worth_logging(count):
            log.warning("Foxglove server: bad input from a client ignored (%d so far): %s", count, why)

    def _run(self) -> None:
        stamper = Stamper()  # log times as a recording has them (protocol.log_format)
        next_field = 0.0
        ns = 0  # the latest log time given
        while not self._stopping.is_set():
            item: object = None  # None while drawing the field
            try:  # all of it: nothing a module or the SDK raises may end the server
                now = time.monotonic()
                if now >= next_field:  # a client that subscribes later still gets the field within FIELD_PERIOD
                    next_field = now + FIELD_PERIOD
                    if FIELD_TOPIC in self._watched:
                        self.channels.log([(FIELD_TOPIC, field_scene(ns))], ns)
                try:
                    item = self._queue.get(timeout=FIELD_PERIOD)
                except queue.Empty:
                    continue
                if item is _STOP:
                    return
                if not isinstance(item, Message):
                    raise TypeError(f"not a message: a {type(item).__name__}")
                ns, _ = stamper.stamp(item)
                converted = self.converter.convert(item, ns, self._watched)  # only what a client watches
                self.channels.log(converted, ns)
                self.sent += len(converted)
            except Exception:
                self._count_failure(item)

    def _count_failure(self, item: object) -> None:
        """Count one message that could not be converted or sent (None: the field); a log line at the 1st, 2nd,
        4th, ... one."""
        with self._lock:
            self.failed += 1
            failed = self.failed
        what = "the field" if item is None else f"a {getattr(item, 'TYPE', type(item).__name__)} message"
        if worth_logging(failed):
            log.exception("Foxglove server: %s cannot be converted (%d so far)", what, failed)
