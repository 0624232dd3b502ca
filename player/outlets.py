"""Outlets: the Dock as the Core sees it, plus the player's other outlets (log recorder, crash log, console).

The Core publishes with `dock.wants(stream)` / `dock.publish(msg)`, a frame's messages through a FrameBatch
(`wanted(streams)`, then one `publish_all(messages)` for the monitors and the hooks' messages together), and
takes commands with `dock.take_commands()` / `dock.reply(...)`. Outlets offers that
same interface and fans it out: a message goes to the dock and to every sink that
wants its stream (a LogRecorder recording every stream, the crash log taking crash
reports), and commands come from the dock and from the console alike. So a stream
any module adds to the Core is recorded without touching the recorder, and the
Core's per-frame flow stays as it is. The composition root sets `core.dock = outlets`.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from typing import Any, Protocol

from player.dock import Dock
from protocol.messages import Command, CommandResult
from protocol.schema import Message
from protocol.throttle import worth_logging

log = logging.getLogger("player.outlets")


class Sink(Protocol):
    """Something the Core's messages can go to."""

    def wants(self, stream: str) -> bool: ...

    def publish(self, msg: Message) -> None: ...


class FrameOutlet(Sink, Protocol):
    """What the Core publishes a frame's monitors to (the Dock, Outlets): a Sink that answers for a frame's
    streams at once and takes its messages together, so the per-message bookkeeping is paid once a frame."""

    def wanted(self, streams: Iterable[str]) -> frozenset[str]:
        """Those of `streams` a message of which would be taken now."""
        ...

    def publish_all(self, messages: Sequence[Message]) -> None:
        """`publish` each message, in order."""
        ...


class FrameBatch:
    """One frame's messages to an outlet, sent together: the Core's monitors, its PlayerStatus and the hooks'
    messages (the truth monitor's) go in one `publish_all`, so the dock's bookkeeping and each station's
    writer wake-up are paid once a frame, not once per publisher. What is wanted is asked of the outlet once
    per stream a frame. Collected messages go out in `send`; none is lost to a publisher that fails later."""

    def __init__(self, outlet: FrameOutlet, ahead: Iterable[str] = ()) -> None:
        """`ahead`: streams asked about with the first look, whoever publishes them (one look for the frame)."""
        self.outlet = outlet
        self.messages: list[Message] = []
        self._wanted: dict[str, bool] = {}  # stream -> whether the outlet wanted it when first asked this frame
        self._ahead = tuple(ahead)

    def wanted(self, streams: Iterable[str]) -> frozenset[str]:
        """Those of `streams` the outlet wants (asked once a frame for each stream)."""
        streams = tuple(streams)
        unasked = [s for s in dict.fromkeys((*streams, *self._ahead)) if s not in self._wanted]  # each once
        self._ahead = ()
        if unasked:
            found = self.outlet.wanted(unasked)
            self._wanted.update((s, s in found) for s in unasked)
        return frozenset(s for s in streams if self._wanted[s])

    def wants(self, stream: str) -> bool:
        """Whether the outlet wants `stream` this frame."""
        return stream in self.wanted((stream,))

    def publish(self, msg: Message) -> None:
        """Keep `msg` for `send`."""
        self.messages.append(msg)

    def publish_all(self, messages: Sequence[Message]) -> None:
        """Keep `messages`, in order, for `send`."""
        self.messages.extend(messages)

    def send(self) -> None:
        """Hand what was kept to the outlet, in one go."""
        messages, self.messages = self.messages, []
        if messages:
            self.outlet.publish_all(messages)


class CommandSource(Protocol):
    """Something commands come from and replies go back to (the Dock, the console)."""

    def take_commands(self) -> Sequence[tuple[Any, Command]]: ...

    def reply(self, origin: Any, result: CommandResult) -> None: ...

    @property
    def refused(self) -> int:
        """Commands it answered busy instead of queueing them."""
        ...


class Outlets:
    """The dock, the sinks and the command sources behind one Dock-like face."""

    def __init__(self, dock: Dock, sinks: Sequence[Sink] = (), sources: Sequence[CommandSource] = ()) -> None:
        self.dock = dock
        self.sinks: list[Sink] = list(sinks)
        self.sources: list[CommandSource] = [dock, *sources]
        self.sink_errors = 0

    def add_sink(self, sink: Sink) -> None:
        """Send the Core's messages to `sink` too (e.g. a LogRecorder started from the command line)."""
        self.sinks.append(sink)

    def remove_sink(self, sink: Sink) -> None:
        """Stop sending to `sink` (no error if it was not there)."""
        if sink in self.sinks:
            self.sinks.remove(sink)

    def add_source(self, source: CommandSource) -> None:
        """Take commands from `source` too (the console)."""
        self.sources.append(source)

    # --- the Dock's face ---------------------------------------------------------------

    def wants(self, stream: str) -> bool:
        """Whether the dock or any sink would take a message of `stream` now."""
        return self.dock.wants(stream) or any(sink.wants(stream) for sink in list(self.sinks))

    def wanted(self, streams: Iterable[str]) -> frozenset[str]:
        """Those of `streams` the dock or some sink would take a message of now."""
        streams = tuple(streams)
        sinks = list(self.sinks)
        return self.dock.wanted(streams) | {s for s in streams if any(sink.wants(s) for sink in sinks)}

    def publish(self, msg: Message) -> None:
        """To the dock (which sends it to the stations due for it) and to every sink that wants it; never raises."""
        self.publish_all((msg,))

    def publish_all(self, messages: Sequence[Message]) -> None:
        """`publish` each message, in order: the dock takes them in one go."""
        self.dock.publish_all(messages)
        for sink in list(self.sinks):
            for msg in messages:
                try:
                    if sink.wants(msg.TYPE):
                        sink.publish(msg)
                except Exception:  # a sink's bug must not become the Core's
                    self.sink_errors += 1
                    if worth_logging(self.sink_errors):  # no flood at 30 Hz
                        log.exception("outlet %r failed (%d failures so far)", sink, self.sink_errors)

    def take_commands(self) -> list[tuple[tuple[CommandSource, Any], Command]]:
        """Commands from every source since the last call; each comes with where its reply goes."""
        out = []
        for source in self.sources:
            out += [((source, origin), command) for origin, command in source.take_commands()]
        return out

    def reply(self, origin: tuple[CommandSource, Any], result: CommandResult) -> None:
        """Answer a command where it came from."""
        source, who = origin
        source.reply(who, result)

    @property
    def dropped(self) -> int:
        """Monitor messages the dock dropped for slow stations."""
        return self.dock.dropped

    @property
    def refused(self) -> int:
        """Commands refused busy by every source (dock, console) because their inbox was full."""
        return sum(source.refused for source in self.sources)

    @property
    def station_count(self) -> int:
        return self.dock.station_count

    @property
    def port(self) -> int:
        return self.dock.port
