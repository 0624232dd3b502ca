"""Our messages to Foxglove channels: the Conversions of each message type, and the channels they write to.

`Converter` picks the conversions of a message's type (every one registered for it; a type with none is kept
whole as JSON, protocol.foxglove_conversion) and `FoxgloveChannels` holds one Foxglove channel per topic on a
Foxglove context (an MCAP file's or a live server's), made from the topic's kind. The exporter
(station/foxglove/export.py) and the player's live server (player/foxglove/live_server.py) share both.
"""

from __future__ import annotations

import collections
from collections.abc import Container, Iterable, Mapping
from typing import Any

import foxglove
import foxglove.channels

from protocol.foxglove_conversion import Conversion, Converted, Json, Kind, json_conversion
from protocol.schema import Message, message_class


class Converter:
    """The conversions of each message type; a type without any is kept whole as JSON."""

    def __init__(self, conversions: Iterable[Conversion], json_types: Iterable[str] = ()) -> None:
        """`json_types`: types to keep as JSON if they have no conversion, declared now (a live server advertises
        its channels before any message); other types without one get theirs when first seen."""
        self._by_type: dict[str, list[Conversion]] = collections.defaultdict(list)
        for conversion in conversions:
            self._by_type[conversion.message_type].append(conversion)
        for name in json_types:
            self._for_type(name)

    def _for_type(self, name: str) -> list[Conversion]:
        found = self._by_type.get(name)
        if not found:
            found = self._by_type[name] = [json_conversion(message_class(name))]
        return found

    @property
    def topics(self) -> dict[str, Kind]:
        """Every topic the declared conversions write, with its kind."""
        return {t: k for conversions in self._by_type.values() for c in conversions for t, k in c.topics.items()}

    @property
    def types(self) -> tuple[str, ...]:
        """The message types with conversions (their own, or JSON) so far."""
        return tuple(self._by_type)

    def topics_of(self, message_type: str) -> tuple[str, ...]:
        """The topics a message of `message_type` is written to (none if the type has no conversion yet)."""
        return tuple(t for c in self._by_type.get(message_type, ()) for t in c.topics)

    def conversions(self, message_type: str) -> list[Conversion]:
        """The conversions of `message_type` (its JSON conversion if it has none)."""
        return self._for_type(message_type)

    def convert(self, msg: Message, ns: int, watched: Container[str] | None = None) -> Converted:
        """(topic, payload) pairs of `msg` at log time `ns`; raises what a conversion raises on bad data.
        `watched`: only the conversions writing to at least one of these topics run (a live server's
        subscriptions); None: every one (an export)."""
        out: Converted = []
        for conversion in self._for_type(msg.TYPE):
            if watched is None or any(topic in watched for topic in conversion.topics):
                out += conversion.convert(msg, ns)
        return out


def make_channel(topic: str, kind: Kind, context: foxglove.Context) -> Any:
    """A Foxglove channel on `context`: of a well-known schema (a Foxglove message class) or JSON (a JSON schema)."""
    if isinstance(kind, dict):
        return foxglove.Channel(topic, schema=kind, context=context)
    return getattr(foxglove.channels, f"{kind.__name__}Channel")(topic, context=context)


class FoxgloveChannels:
    """One Foxglove channel per topic on one context, made when its topic is added."""

    def __init__(self, context: foxglove.Context, topics: Mapping[str, Kind] = {}) -> None:
        self.context = context
        self._channels: dict[str, Any] = {}
        self.add(topics)

    def add(self, topics: Mapping[str, Kind]) -> None:
        """Make the channels of `topics` not made yet."""
        for topic, kind in topics.items():
            if topic not in self._channels:
                self._channels[topic] = make_channel(topic, kind, self.context)

    def log(self, converted: Converted, ns: int) -> None:
        """Log each (topic, payload) at log time `ns` (its topic's channel must have been added)."""
        for topic, payload in converted:
            channel = self._channels[topic]
            channel.log(payload.value if isinstance(payload, Json) else payload, log_time=ns)
