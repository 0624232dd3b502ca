"""Typed message classes: the registry, the `@message` decorator and field validation.

A message is a frozen dataclass registered under a type name. Its field types are
read from its annotations and checked when a message is decoded, so that later
modules add a message type in one place: their class definition.

Supported field types: bool, int, float, str, bytes, numpy arrays (`np.ndarray`,
with an optional dtype/ndim from `array_field`), other message classes,
`tuple[T, ...]`, `tuple[T1, T2]`, `dict[str, T]`, `T | None`, and `Any`
(a plain msgpack value: None, bool, number, str, bytes, list, map with str keys).
A field removed from a message type is named in its `RETIRED` set: decoding drops it.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from typing import Any, ClassVar, TypeVar

import numpy as np

from protocol.errors import ProtocolError, quote

#: Bumped whenever a message type changes incompatibly.
PROTOCOL_VERSION = 1

_REGISTRY: dict[str, type[Message]] = {}
_FIELD_TYPES: dict[type, dict[str, Any]] = {}

M = TypeVar("M", bound="Message")


class Message:
    """Base of every message. `TYPE` is the wire name (and the stream name)."""

    TYPE: ClassVar[str] = ""
    #: Fields this message type once had: a decoder drops them, so that old logs still decode.
    RETIRED: ClassVar[frozenset[str]] = frozenset()

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(
            values_equal(getattr(self, f.name), getattr(other, f.name))
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
        )

    __hash__ = None  # type: ignore[assignment]


def values_equal(a: Any, b: Any) -> bool:
    """Equality that treats numpy arrays by dtype, shape and content (NaN equals NaN)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return False
        if a.dtype != b.dtype or a.shape != b.shape:
            return False
        return bool(np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(values_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(values_equal(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True  # NaN
    return bool(a == b)


def array_field(dtype: str | None = None, ndim: int | None = None, **kwargs: Any) -> Any:
    """A dataclass field holding a numpy array of the given dtype and number of dimensions."""
    return dataclasses.field(metadata={"dtype": dtype, "ndim": ndim}, **kwargs)


def message(name: str) -> typing.Callable[[type[M]], type[M]]:
    """Class decorator: make `cls` a frozen dataclass and register it as message `name`."""

    def register(cls: type[M]) -> type[M]:
        if name in _REGISTRY:
            raise ValueError(f"message type {name!r} is registered twice")
        cls.TYPE = name
        dc = dataclasses.dataclass(frozen=True, eq=False)(cls)
        _REGISTRY[name] = dc
        return dc

    return register


def registry() -> dict[str, type[Message]]:
    """Type name -> message class, for every registered message."""
    return dict(_REGISTRY)


def message_class(name: str) -> type[Message]:
    """The class registered as `name`; ProtocolError if there is none."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ProtocolError(f"unknown message type {quote(name)}") from None


def field_types(cls: type) -> dict[str, Any]:
    """Resolved annotations of a message dataclass's fields (cached)."""
    found = _FIELD_TYPES.get(cls)
    if found is None:
        hints = typing.get_type_hints(cls)
        found = {f.name: hints[f.name] for f in dataclasses.fields(cls)}
        _FIELD_TYPES[cls] = found
    return found


# --- converters by kind of field type (the one-pass encoder's and decoder's) -------

Converter = typing.Callable[[Any], Any]


@dataclasses.dataclass(frozen=True)
class ConverterKinds:
    """The makers of one set of field converters (protocol/checked_plain.py's, protocol/plain_decoder.py's), one
    per kind of field type: `build_converter` tells the kind and hands the maker its parts."""

    any: Converter  # an Any field
    union: typing.Callable[[list[Converter], bool, Any, Any], Converter]  # options, None fits, the type, meta
    scalars: dict[type, Converter]  # bool, int, float, str, bytes
    array: typing.Callable[[str | None, int | None], Converter]  # dtype, ndim
    message: typing.Callable[[type], Converter]  # a message class
    sequence: typing.Callable[[Converter], Converter]  # tuple[T, ...]: T's
    fixed_tuple: typing.Callable[[list[Converter]], Converter]  # tuple[T1, T2]: each's
    mapping: typing.Callable[[Converter, Converter], Converter]  # dict[K, V]: K's and V's
    unsupported: typing.Callable[[Any, Any], Converter]  # the type, meta


def build_converter(tp: Any, meta: Any, kinds: ConverterKinds) -> Converter:
    """The converter `kinds` makes for field type `tp` (array fields: dtype and ndim from `meta`)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any:
        return kinds.any
    if origin in (typing.Union, types.UnionType):
        options = [build_converter(a, meta, kinds) for a in args if a is not type(None)]
        return kinds.union(options, type(None) in args, tp, meta)
    if tp in kinds.scalars:
        return kinds.scalars[tp]
    if tp is np.ndarray:
        return kinds.array(meta.get("dtype") if meta else None, meta.get("ndim") if meta else None)
    if isinstance(tp, type) and issubclass(tp, Message):
        return kinds.message(tp)
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        return kinds.sequence(build_converter(args[0], None, kinds))
    if origin is tuple:
        return kinds.fixed_tuple([build_converter(a, None, kinds) for a in args])
    if origin is dict:
        return kinds.mapping(build_converter(args[0], None, kinds), build_converter(args[1], None, kinds))
    return kinds.unsupported(tp, meta)


# --- conversion between message objects and plain (msgpack-able) values ---------


def to_plain(value: Any) -> Any:
    """A message (or field value) as plain values: messages become maps of their fields."""
    if isinstance(value, Message):
        return {f.name: to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}  # type: ignore[arg-type]
    if isinstance(value, (tuple, list)):
        return [to_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: to_plain(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        return value.item()
    return value


def from_plain(cls: type[M], body: Any, where: str) -> M:
    """Build message `cls` from a plain map, validating every field; ProtocolError if malformed."""
    if not isinstance(body, dict):
        raise ProtocolError(f"{where}: expected a map of fields, got {type(body).__name__}")
    types_ = field_types(cls)
    unknown = set(body) - set(types_) - cls.RETIRED
    if unknown:
        raise ProtocolError(f"{where}: unknown field(s) {quote(sorted(unknown, key=quote))}")
    values = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if f.name not in body:
            if f.default is not dataclasses.MISSING:
                values[f.name] = f.default
                continue
            if f.default_factory is not dataclasses.MISSING:
                values[f.name] = f.default_factory()
                continue
            raise ProtocolError(f"{where}: missing field {f.name!r}")
        values[f.name] = convert_field(types_[f.name], body[f.name], f"{where}.{f.name}", f.metadata)
    try:
        return cls(**values)
    except ProtocolError:
        raise
    except Exception as exc:  # a __post_init__ check
        raise ProtocolError(f"{where}: {exc}") from None


def convert_field(tp: Any, value: Any, where: str, meta: Any = None) -> Any:
    """The plain `value` of a field of type `tp` as the field holds it (array fields: dtype and ndim from `meta`);
    ProtocolError naming `where` if it does not fit."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        _check_plain(value, where)
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        errors = []
        for option in options:
            try:
                return convert_field(option, value, where, meta)
            except ProtocolError as exc:
                errors.append(str(exc))
        raise ProtocolError(errors[0] if len(errors) == 1 else f"{where}: no type of {tp} fits: {errors}")
    if tp is bool:
        if not isinstance(value, bool):
            raise ProtocolError(f"{where}: expected bool, got {type(value).__name__}")
        return value
    if tp is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ProtocolError(f"{where}: expected int, got {type(value).__name__}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ProtocolError(f"{where}: expected float, got {type(value).__name__}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ProtocolError(f"{where}: expected str, got {type(value).__name__}")
        return value
    if tp is bytes:
        if not isinstance(value, bytes):
            raise ProtocolError(f"{where}: expected bytes, got {type(value).__name__}")
        return value
    if tp is np.ndarray:
        return _check_array(value, where, meta)
    if isinstance(tp, type) and issubclass(tp, Message):
        return from_plain(tp, value, where)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ProtocolError(f"{where}: expected a list, got {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(convert_field(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ProtocolError(f"{where}: expected {len(args)} items, got {len(value)}")
        return tuple(convert_field(a, v, f"{where}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if origin is dict:
        if not isinstance(value, dict):
            raise ProtocolError(f"{where}: expected a map, got {type(value).__name__}")
        key_type, value_type = args
        return {
            convert_field(key_type, k, f"{where} key"): convert_field(value_type, v, f"{where}[{quote(k)}]")
            for k, v in value.items()
        }
    raise ProtocolError(f"{where}: field type {tp!r} is not supported by the codec")


def _check_array(value: Any, where: str, meta: Any) -> np.ndarray:
    if not isinstance(value, np.ndarray):
        raise ProtocolError(f"{where}: expected an array, got {type(value).__name__}")
    dtype = meta.get("dtype") if meta else None
    ndim = meta.get("ndim") if meta else None
    # Byte order is the codec's business (it sends little-endian), not the field's.
    if dtype is not None and value.dtype.newbyteorder("=") != np.dtype(dtype):
        raise ProtocolError(f"{where}: expected dtype {dtype}, got {value.dtype}")
    if ndim is not None and value.ndim != ndim:
        raise ProtocolError(f"{where}: expected {ndim} dimensions, got {value.ndim}")
    return value


def _check_plain(value: Any, where: str, depth: int = 0) -> None:
    if depth > 32:
        raise ProtocolError(f"{where}: nested too deeply")
    if value is None or isinstance(value, (bool, int, float, str, bytes)):
        return
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _check_plain(v, f"{where}[{i}]", depth + 1)
        return
    if isinstance(value, dict):
        for k, v in value.items():
            if not isinstance(k, str):
                raise ProtocolError(f"{where}: map keys must be str, got {type(k).__name__}")
            _check_plain(v, f"{where}[{quote(k)}]", depth + 1)
        return
    raise ProtocolError(f"{where}: {type(value).__name__} is not a plain value")
