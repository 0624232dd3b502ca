"""A message's plain body built and checked in one pass: the send path's cheap receiver check.

`to_plain` then `from_plain` on every message sent (what the codec did) builds the body and then decodes it
back, walking the field types anew each time. Here each message class gets, once, a converter per field, made
from its field type: it turns the value into its plain form, as `to_plain` does, and checks as it goes that
`from_plain` would take that plain form. The converters are stricter than `from_plain` where being exact would
cost (e.g. a field typed as a message class must hold an instance of that very class): what they refuse, the
codec hands to the full check, which refuses it with its own clear error or lets it through. So a body they
accept is what `to_plain` gives, byte for byte once packed, and one every receiver takes, as long as the
receiver's `cls(**values)` takes what the sender's constructor took: no message has a validating
`__post_init__` or an `init=False` field (a test checks the latter; the former would need the full check).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from protocol.schema import ConverterKinds, Message, build_converter, field_types

Converter = Callable[[Any], Any]
MAX_PLAIN_DEPTH = 32  # as protocol.schema's check of an Any field: deeper is refused
_PLAIN = frozenset([bool, int, float, str, bytes])  # exact types: the common case, one set look-up

_BODIES: dict[type, Callable[[Any], dict[str, Any]]] = {}  # message class -> its body builder


class Unfit(Exception):
    """A value the converters cannot vouch for (the full check decides)."""


def checked_plain(msg: Message) -> dict[str, Any]:
    """`to_plain(msg)`, checked as `from_plain` would check it; Unfit if it may not pass that check."""
    build = _BODIES.get(type(msg))
    if build is None:
        build = _body_builder(type(msg))
    return build(msg)


def _body_builder(cls: type[Message]) -> Callable[[Any], dict[str, Any]]:
    """The function that builds and checks a `cls` message's body: one function per class, written out field
    by field (a loop over the fields with a converter call each took about twice as long, and the send path
    builds a dozen bodies a camera frame). A field's value of one of its converter's exact types (`_EXACT`) is
    taken as it is, inline; any other value goes to the field's converter."""
    types_ = field_types(cls)
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    scope: dict[str, Any] = {}
    lines = [f"def build(msg):  # {cls.__name__}"]
    for i, name in enumerate(names):
        convert = _converter(types_[name], dataclasses.fields(cls)[i].metadata)  # type: ignore[arg-type]
        scope[f"convert{i}"], scope[f"exact{i}"] = convert, _EXACT.get(convert, frozenset())
        lines.append(f"    v{i} = msg.{name}")
        lines.append(f"    if type(v{i}) not in exact{i}: v{i} = convert{i}(v{i})")
    lines.append("    return {" + ", ".join(f"{name!r}: v{i}" for i, name in enumerate(names)) + "}")
    exec("\n".join(lines), scope)  # noqa: S102 - our own source, from the dataclass's field names
    build: Callable[[Any], dict[str, Any]] = scope["build"]
    _BODIES[cls] = build  # before its nested classes' builders need it: a class may hold its own kind
    return build


def _converter(tp: Any, meta: Any = None) -> Converter:
    """The converter for field type `tp` (array fields: dtype and ndim from `meta`)."""
    return build_converter(tp, meta, _KINDS)


def _unsupported(value: Any) -> Any:
    raise Unfit


#: A converter's exact types: values of these types it returns as they are (a body builder takes them inline).
_EXACT: dict[Converter, frozenset[type]] = {}


def _scalar(exact: frozenset[type], accepts: Callable[[Any], bool]) -> Converter:
    """A converter for a scalar field: values of the `exact` types pass at once (the common case), others
    (numpy scalars, subclasses) as to_plain makes them and if `accepts` them."""

    def convert(value: Any) -> Any:
        if type(value) in exact:
            return value
        if isinstance(value, np.generic):
            value = value.item()
        if not accepts(value):
            raise Unfit
        return value

    _EXACT[convert] = exact
    return convert


_SCALARS: dict[type, Converter] = {
    bool: _scalar(frozenset([bool]), lambda v: isinstance(v, bool)),
    int: _scalar(frozenset([int]), lambda v: isinstance(v, int) and not isinstance(v, bool)),
    float: _scalar(frozenset([float, int]), lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)),
    str: _scalar(frozenset([str]), lambda v: isinstance(v, str)),
    bytes: _scalar(frozenset([bytes]), lambda v: isinstance(v, bytes)),
}


def _any(value: Any, depth: int = 0) -> Any:
    """A plain msgpack value (None, bool, number, str, bytes, list, map with str keys), as to_plain makes it."""
    if depth > MAX_PLAIN_DEPTH:
        raise Unfit
    if value is None or type(value) in _PLAIN:
        return value
    if isinstance(value, np.generic):  # before the subclasses: np.float64 is a float, to_plain takes its item
        item = value.item()
        if isinstance(item, np.generic):  # longdouble, clongdouble: item() gives the numpy scalar back
            raise Unfit
        return _any(item, depth)
    if isinstance(value, (bool, int, float, str, bytes)):
        return value
    if isinstance(value, (tuple, list)):
        return [_any(v, depth + 1) for v in value]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise Unfit
        return {k: _any(v, depth + 1) for k, v in value.items()}
    raise Unfit  # an array, a message, any other object: not plain


def _union(options: list[Converter], optional: bool) -> Converter:
    def convert(value: Any) -> Any:
        if value is None and optional:
            return None
        for option in options:
            try:
                return option(value)
            except Unfit:
                continue
        raise Unfit

    if len(options) == 1 and options[0] in _EXACT:  # e.g. `float | None`: None or the scalar's exact types pass
        _EXACT[convert] = _EXACT[options[0]] | ({type(None)} if optional else set())
    return convert


def _array(dtype: str | None, ndim: int | None) -> Converter:
    expected = np.dtype(dtype) if dtype is not None else None

    def convert(value: Any) -> Any:
        if not isinstance(value, np.ndarray):
            raise Unfit
        dtype = value.dtype
        if expected is not None and dtype != expected and dtype.newbyteorder("=") != expected:  # the first: cheap
            raise Unfit
        if ndim is not None and value.ndim != ndim:
            raise Unfit
        return value

    return convert


def _message(cls: type[Message]) -> Converter:
    def convert(value: Any) -> Any:
        if type(value) is not cls:  # a map or another class might fit too: the full check decides
            raise Unfit
        return checked_plain(value)

    return convert


def _sequence(item: Converter) -> Converter:
    exact = _EXACT.get(item)

    def convert(value: Any) -> Any:
        if not isinstance(value, (tuple, list)):
            raise Unfit
        if exact is not None:  # items of a scalar type: those of its exact types pass as they are
            return [v if type(v) in exact else item(v) for v in value]
        return [item(v) for v in value]

    return convert


def _fixed_tuple(items: list[Converter]) -> Converter:
    exact = _EXACT.get(items[0]) if items and all(item is items[0] for item in items) else None

    def convert(value: Any) -> Any:
        if not isinstance(value, (tuple, list)) or len(value) != len(items):
            raise Unfit
        if exact is not None:  # e.g. tuple[float, float]: items of the scalar's exact types pass as they are
            return [v if type(v) in exact else items[0](v) for v in value]
        return [item(v) for item, v in zip(items, value)]

    return convert


def _mapping(key: Converter, item: Converter) -> Converter:
    def convert(value: Any) -> Any:
        if not isinstance(value, dict):
            raise Unfit
        for k in value:
            key(k)  # to_plain keeps keys as they are; from_plain checks them
        return {k: item(v) for k, v in value.items()}

    return convert


_KINDS = ConverterKinds(
    _any, lambda options, optional, tp, meta: _union(options, optional), _SCALARS, _array, _message, _sequence,
    _fixed_tuple, _mapping, lambda tp, meta: _unsupported,
)  # fmt: skip
