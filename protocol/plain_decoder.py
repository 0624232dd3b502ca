"""A message built from its plain body in one pass: the receive path's fast check.

`from_plain` (protocol/schema.py) walks a message's field types anew for every message received, asking
`typing.get_origin` of each field each time: decoding a camera frame spent most of its time there. Here each
message class gets, once, a decoder written out field by field, each field with a converter made once from its
field type. The converters are stricter than `from_plain` (every field present, exact types, arrays of their
very dtype): a body they cannot vouch for raises Misfit, and `message_from_plain` hands it to `from_plain`,
which builds it or refuses it with its own error naming what and where. So a body the decoders accept gives the
message `from_plain` gives, and one they refuse gets `from_plain`'s answer, error or message.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from protocol.errors import ProtocolError
from protocol.schema import Converter, ConverterKinds, Message, build_converter, convert_field, field_types, from_plain

M = TypeVar("M", bound=Message)

_DECODERS: dict[type, Callable[[Any], Any]] = {}  # message class -> its decoder


class Misfit(Exception):
    """A body or value the fast decoders cannot vouch for (`from_plain` decides)."""


def message_from_plain(cls: type[M], body: Any, where: str) -> M:
    """`from_plain(cls, body, where)`: the message, or ProtocolError naming what is wrong and where."""
    decoder = _DECODERS.get(cls) or _decoder(cls)
    try:
        return decoder(body)  # type: ignore[no-any-return]
    except Misfit:
        return from_plain(cls, body, where)


def _decoder(cls: type[Message]) -> Callable[[Any], Any]:
    """The function that builds a `cls` message from its body, written out field by field, as checked_plain's body
    builders are (no loop over the fields). A field's value of its converter's exact type (`_EXACT`) is taken as it
    is, inline; any other value goes to the field's converter. Built twice at worst by two threads at once."""
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    types_ = field_types(cls)
    scope: dict[str, Any] = {"Misfit": Misfit, "cls": cls, "names": frozenset(f.name for f in fields)}
    lines = [
        f"def decode(body):  # {cls.__name__}",
        "    if type(body) is not dict or body.keys() != names: raise Misfit",
    ]
    for i, f in enumerate(fields):
        convert = _converter(types_[f.name], f.metadata)
        scope[f"convert{i}"], scope[f"exact{i}"] = convert, _EXACT.get(convert)
        lines.append(f"    v{i} = body[{f.name!r}]")
        check = f"type(v{i}) is not exact{i}" if scope[f"exact{i}"] is not None else "True"
        lines.append(f"    if {check}: v{i} = convert{i}(v{i})")
    lines += [
        "    try:",
        "        return cls(" + ", ".join(f"{f.name}=v{i}" for i, f in enumerate(fields)) + ")",
        "    except Exception:",  # a __post_init__ check: from_plain words its error
        "        raise Misfit from None",
    ]
    exec("\n".join(lines), scope)  # noqa: S102 - our own source, from the dataclass's field names
    decode: Callable[[Any], Any] = scope["decode"]
    _DECODERS[cls] = decode
    return decode


#: A converter's exact type: a value of that very type it returns as it is (a decoder takes it inline).
_EXACT: dict[Converter, type] = {}


def _converter(tp: Any, meta: Any = None) -> Converter:
    """The converter for field type `tp` (array fields: dtype and ndim from `meta`)."""
    return build_converter(tp, meta, _KINDS)


def _union(options: list[Converter], optional: bool, tp: Any, meta: Any) -> Converter:
    if len(options) == 1 and optional:
        return _optional(options[0])
    return _checked(tp, meta)  # several types: from_plain's order of trying them decides


def _checked(tp: Any, meta: Any) -> Converter:
    """from_plain's conversion of a value of field type `tp`, its refusal a Misfit (from_plain words it)."""

    def convert(value: Any) -> Any:
        try:
            return convert_field(tp, value, "", meta)
        except ProtocolError:
            raise Misfit from None

    return convert


def _scalar(exact: type, convert: Converter) -> Converter:
    _EXACT[convert] = exact
    return convert


def _exactly(tp: type) -> Converter:
    """A converter that takes values of type `tp` alone (a bool is not an int here, nor a str subclass a str)."""

    def convert(value: Any) -> Any:
        if type(value) is not tp:
            raise Misfit
        return value

    return _scalar(tp, convert)


def _float(value: Any) -> float:
    if type(value) is float:
        return value  # type: ignore[no-any-return]
    if type(value) is int:  # msgpack gives an int for a float that is whole when a sender packed an int
        return float(value)
    raise Misfit


_SCALARS: dict[type, Converter] = {tp: _exactly(tp) for tp in (bool, int, str, bytes)}
_SCALARS[float] = _scalar(float, _float)


def _optional(option: Converter) -> Converter:
    def convert(value: Any) -> Any:
        return None if value is None else option(value)

    return convert


def _array(dtype: str | None, ndim: int | None) -> Converter:
    expected = np.dtype(dtype) if dtype is not None else None

    def convert(value: Any) -> Any:  # an array of another byte order or a subclass: from_plain decides
        if type(value) is np.ndarray and (
            (expected is None or value.dtype == expected) and (ndim is None or value.ndim == ndim)
        ):
            return value
        raise Misfit

    return convert


def _message(cls: type[Message]) -> Converter:
    def convert(value: Any) -> Any:  # looked up when called: a class may hold its own kind
        return (_DECODERS.get(cls) or _decoder(cls))(value)

    return convert


def _sequence(item: Converter) -> Converter:
    exact = _EXACT.get(item)

    def convert(value: Any) -> Any:
        if type(value) is not list:
            raise Misfit
        if exact is not None:  # items of a scalar type: those of its exact type pass as they are
            return tuple(v if type(v) is exact else item(v) for v in value)
        return tuple(map(item, value))

    return convert


def _fixed_tuple(items: list[Converter]) -> Converter:
    def convert(value: Any) -> Any:
        if type(value) is not list or len(value) != len(items):
            raise Misfit
        return tuple(item(v) for item, v in zip(items, value))

    return convert


def _mapping(key: Converter, item: Converter) -> Converter:
    def convert(value: Any) -> Any:
        if type(value) is not dict:
            raise Misfit
        return {key(k): item(v) for k, v in value.items()}

    return convert


# Any: from_plain's check of a plain value; a type the codec does not support: from_plain's refusal.
_KINDS = ConverterKinds(
    _checked(Any, None), _union, _SCALARS, _array, _message, _sequence, _fixed_tuple, _mapping, _checked
)
