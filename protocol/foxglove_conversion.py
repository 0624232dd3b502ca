"""How one of our messages becomes Foxglove messages: `Conversion`, and JSON with a JSON schema for the rest.

A Conversion names the message type it reads, the topics it writes with each topic's kind (a Foxglove
well-known message class, e.g. `foxglove.messages.RawImage`, or a JSON schema), and the function that converts
one message at one log time (ns) into (topic, payload) pairs. A payload is a Foxglove message or a `Json`.

What Foxglove's schemas have no place for is kept as JSON rather than dropped: `json_conversion` writes a
whole message of any type as JSON on `/cerberus/TYPE`, with a JSON schema made from its fields
(protocol.schema's field types), so Foxglove's Plot and Raw Messages panels show every field.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from protocol.schema import Message, field_types

JsonSchema = dict[str, Any]
#: A topic's kind: a Foxglove message class (a channel of that schema) or a JSON schema (a JSON channel).
Kind = type | JsonSchema
JSON_PREFIX = "/cerberus/"  # topic of a message kept whole as JSON: JSON_PREFIX + its type


@dataclass(frozen=True)
class Json:
    """A JSON message (a plain dict that its topic's JSON schema describes)."""

    value: dict[str, Any]


Payload = Any  # a Foxglove message or a Json
Converted = list[tuple[str, Payload]]


@dataclass(frozen=True)
class Conversion:
    """Messages of `message_type` to Foxglove: `convert(msg, log time ns)` gives (topic, payload) pairs on `topics`."""

    message_type: str
    topics: Mapping[str, Kind]
    convert: Callable[[Any, int], Converted]


def number_schema(title: str, fields: Mapping[str, str]) -> JsonSchema:
    """A JSON schema of an object of exactly these numbers (each may be null: NaN and infinity are not JSON), with
    descriptions: every field required and no other allowed, so a renamed or missing field fails validation."""
    return {
        "title": title,
        "type": "object",
        "properties": {name: {"type": ["number", "null"], "description": text} for name, text in fields.items()},
        "required": list(fields),
        "additionalProperties": False,
    }


def finite(value: float) -> float | None:
    """`value`, or None if it is not finite (JSON has no NaN or infinity)."""
    return value if math.isfinite(value) else None


def _type_schema(tp: Any) -> JsonSchema:
    """The JSON schema of a message field's Python type (protocol.schema's supported types)."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return {}
    if origin in (Union, types.UnionType):
        options = [_type_schema(a) for a in typing.get_args(tp) if a is not type(None)]
        return {"anyOf": [*options, {"type": "null"}]}
    if tp is bool:
        return {"type": "boolean"}
    if tp is int:
        return {"type": "integer"}
    if tp is float:
        return {"type": ["number", "null"]}  # null: a NaN or an infinity
    if tp is str:
        return {"type": "string"}
    if tp is bytes:
        return {"type": "string", "description": "hex"}
    if tp is np.ndarray:
        return {"type": "array"}
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return {"type": "array", "items": _type_schema(args[0])}
        return {"type": "array", "prefixItems": [_type_schema(a) for a in args]}
    if origin is dict:
        return {"type": "object", "additionalProperties": _type_schema(typing.get_args(tp)[1])}
    if isinstance(tp, type) and issubclass(tp, Message):
        return _object_schema(tp)
    return {}


def _object_schema(cls: type[Message]) -> JsonSchema:
    return {
        "type": "object",
        "properties": {name: _type_schema(tp) for name, tp in field_types(cls).items()},
        "required": list(field_types(cls)),
    }


def json_schema(cls: type[Message]) -> JsonSchema:
    """The JSON schema of a message type's JSON form (`to_json`), titled by its type."""
    return {"title": f"cerberus.{cls.TYPE}", **_object_schema(cls)}


def to_json(value: Any) -> Any:
    """A message (or field value) as JSON values: arrays as lists, non-finite numbers as null, bytes as hex."""
    if isinstance(value, Message):
        return {f.name: to_json(getattr(value, f.name)) for f in dataclasses.fields(value)}  # type: ignore[arg-type]
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "f" and not np.all(np.isfinite(value)):
            return [to_json(v) for v in value.tolist()]
        return value.tolist()
    if isinstance(value, (tuple, list)):
        return [to_json(v) for v in value]
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return finite(value)
    if isinstance(value, bytes):
        return value.hex()
    return value


def json_conversion(cls: type[Message]) -> Conversion:
    """`cls`'s messages whole, as JSON on JSON_PREFIX + its type."""
    topic = JSON_PREFIX + cls.TYPE

    def convert(msg: Message, ns: int) -> Converted:
        return [(topic, Json(to_json(msg)))]

    return Conversion(cls.TYPE, {topic: json_schema(cls)}, convert)
