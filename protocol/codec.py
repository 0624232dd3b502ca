"""msgpack codec: a message travels as the map {type, seq, t, body}.

numpy arrays are a msgpack extension (code 1) holding [dtype, shape, bytes].
Decoding checks the envelope, the type name and every field; anything malformed
raises ProtocolError, never another exception type.
"""

from __future__ import annotations

import functools
import math
import threading
from dataclasses import dataclass
from numbers import Integral, Real
from typing import Any

import msgpack
import numpy as np

from protocol.checked_plain import Unfit, checked_plain
from protocol.errors import ProtocolError, quote
from protocol.plain_decoder import message_from_plain
from protocol.schema import Message, field_types, from_plain, message_class, to_plain

ARRAY_EXT = 1
#: dtypes an array may have on the wire (little-endian or byte-order free).
ARRAY_DTYPES = frozenset(["|b1", "|u1", "|i1", "<u2", "<i2", "<u4", "<i4", "<u8", "<i8", "<f2", "<f4", "<f8"])
MAX_ARRAY_DIMS = 8
_BODY_KEY = msgpack.packb("body")
ARRAY_HEADS = 1024  # (dtype, shape) pairs whose extension head is kept (Regions' shapes vary with the regions seen)


@dataclass(frozen=True)
class Envelope:
    """A decoded message with its sender's sequence number and time stamp (s)."""

    seq: int
    t: float
    message: Message

    @property
    def type(self) -> str:
        return self.message.TYPE


_WITH_ARRAYS: dict[type, bool] = {}  # message class -> whether it has an array field


def _has_arrays(cls: type) -> bool:
    """Whether message class `cls` has an array field (found once per class)."""
    found = _WITH_ARRAYS.get(cls)
    if found is None:
        found = _WITH_ARRAYS[cls] = any(t is np.ndarray for t in field_types(cls).values())
    return found


def _default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        # The common case, sent as it lies in memory (a subclass's `data` may be no buffer: it takes the copy below)
        if type(obj) is np.ndarray and obj.flags.c_contiguous and obj.dtype.byteorder != ">":
            return msgpack.ExtType(ARRAY_EXT, _array_head(obj.dtype, obj.shape) + obj.data)
        arr = np.ascontiguousarray(obj)
        if arr.dtype.byteorder == ">":
            arr = arr.astype(arr.dtype.newbyteorder("<"))
        return msgpack.ExtType(ARRAY_EXT, _array_head(arr.dtype, arr.shape) + arr.tobytes())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, int):  # msgpack hands us the ints it cannot pack
        raise ProtocolError(f"integer {obj} is outside msgpack's 64-bit range")
    raise ProtocolError(f"{type(obj).__name__} cannot be encoded")


@functools.lru_cache(maxsize=ARRAY_HEADS)
def _array_head(dtype: np.dtype, shape: tuple[int, ...]) -> bytes:
    """The array extension's payload up to the data: what `msgpack.packb([dtype.str, list(shape), data],
    use_bin_type=True)` gives before `data`'s bytes (packed once per dtype and shape, not per message)."""
    if dtype.str not in ARRAY_DTYPES:
        raise ProtocolError(f"arrays of dtype {dtype} cannot be sent")
    size = dtype.itemsize * math.prod(shape)
    return b"\x93" + msgpack.packb(dtype.str) + msgpack.packb(list(shape)) + _bin_head(size)


def _bin_head(size: int) -> bytes:
    """The msgpack head of a bin of `size` bytes (bin 8, 16 or 32, as msgpack packs bytes with use_bin_type)."""
    if size < 1 << 8:
        return b"\xc4" + size.to_bytes(1, "big")
    if size < 1 << 16:
        return b"\xc5" + size.to_bytes(2, "big")
    return b"\xc6" + size.to_bytes(4, "big")


_packers = threading.local()  # one msgpack Packer per thread, kept: packb makes (and frees) a new one per call


def _pack(body: Any) -> bytes:
    """msgpack.packb(body, default=_default, use_bin_type=True), with this thread's Packer (it resets on errors)."""
    packer = getattr(_packers, "packer", None)
    if packer is None:
        packer = _packers.packer = msgpack.Packer(default=_default, use_bin_type=True)
    return packer.pack(body)  # type: ignore[no-any-return]


def _pack_arrays(body: dict[str, Any]) -> bytes:
    """`_pack(body)` for a map with arrays among its values (an image, a Regions' columns): the same bytes, with
    each array's data copied once, into the result, not first into an extension's bytes, then into the packer's
    buffer and then out of it (a camera image is 100 kB, copied every frame a station watches)."""
    packer = getattr(_packers, "streaming", None)
    if packer is None:  # this one keeps what it packed until asked for it (autoreset off)
        packer = _packers.streaming = msgpack.Packer(default=_default, use_bin_type=True, autoreset=False)
    parts: list[Any] = []
    try:
        packer.pack_map_header(len(body))
        for key, value in body.items():
            packer.pack(key)
            if type(value) is np.ndarray and value.flags.c_contiguous and value.dtype.byteorder != ">":
                head = _array_head(value.dtype, value.shape)
                parts += (packer.bytes(), _ext_head(len(head) + value.nbytes), head, value.data)
                packer.reset()
            else:
                packer.pack(value)
        parts.append(packer.bytes())
    finally:
        packer.reset()
    return b"".join(parts)


_FIXEXT = {1: b"\xd4", 2: b"\xd5", 4: b"\xd6", 8: b"\xd7", 16: b"\xd8"}  # size -> msgpack's fixext head
_ARRAY_CODE = ARRAY_EXT.to_bytes(1, "big")


def _ext_head(size: int) -> bytes:
    """The msgpack head of an array extension of `size` bytes, as msgpack packs an ExtType (fixext for 1, 2, 4,
    8 and 16 bytes, else ext 8, 16 or 32), with its type code."""
    if size in _FIXEXT:
        return _FIXEXT[size] + _ARRAY_CODE
    if size < 1 << 8:
        return b"\xc7" + size.to_bytes(1, "big") + _ARRAY_CODE
    if size < 1 << 16:
        return b"\xc8" + size.to_bytes(2, "big") + _ARRAY_CODE
    return b"\xc9" + size.to_bytes(4, "big") + _ARRAY_CODE


#: The msgpack str of each dtype allowed on the wire -> that dtype (an array extension's head starts with it).
_WIRE_DTYPES = {msgpack.packb(name): np.dtype(name) for name in ARRAY_DTYPES}
_SHAPE_INT = {0xCC: 1, 0xCD: 2, 0xCE: 4}  # msgpack's uint 8, 16 and 32 heads -> their bytes (a dimension's size)
_BIN_SIZE = {0xC4: 1, 0xC5: 2, 0xC6: 4}  # msgpack's bin 8, 16 and 32 heads -> the bytes of their length


def _array_at(data: bytes) -> np.ndarray | None:
    """The array of an extension's payload as the sender packs it (`_array_head`, then the data), read without
    unpacking it (which copies the data out once more): None if it is in any other form or does not add up
    (`_ext_hook`'s full reading then decides, with its error naming the fault)."""
    if len(data) < 3 or data[0] != 0x93 or not 0xA0 <= data[1] <= 0xBF:  # [fixstr dtype, shape, bin data]
        return None
    at = 2 + (data[1] & 0x1F)
    dtype = _WIRE_DTYPES.get(data[1:at])
    if dtype is None or at >= len(data) or not 0x90 <= data[at] <= 0x90 + MAX_ARRAY_DIMS:
        return None
    shape, at = [], at + 1
    for _ in range(data[at - 1] & 0x0F):
        if at >= len(data):
            return None
        head = data[at]
        if head < 0x80:  # a positive fixint
            shape.append(head)
            at += 1
            continue
        size = _SHAPE_INT.get(head)
        if size is None:
            return None
        shape.append(int.from_bytes(data[at + 1 : at + 1 + size], "big"))
        at += 1 + size
    size = _BIN_SIZE.get(data[at]) if at < len(data) else None
    if size is None:
        return None
    length = int.from_bytes(data[at + 1 : at + 1 + size], "big")
    at += 1 + size
    if at + length != len(data) or length != dtype.itemsize * math.prod(shape):
        return None
    try:
        return np.frombuffer(data, dtype, length // dtype.itemsize, at).reshape(shape).copy()
    except ValueError:  # e.g. an empty array with a dimension beyond numpy's limit
        return None


def _ext_hook(code: int, data: bytes) -> Any:
    if code != ARRAY_EXT:
        raise ProtocolError(f"unknown msgpack extension type {code}")
    array = _array_at(data)
    if array is not None:
        return array
    try:
        dtype, shape, raw = msgpack.unpackb(data, raw=False)
    except Exception as exc:
        raise ProtocolError(f"malformed array extension: {exc}") from None
    if not isinstance(dtype, str) or dtype not in ARRAY_DTYPES:
        raise ProtocolError(f"array dtype {quote(dtype)} is not allowed")
    if (
        not isinstance(shape, list)
        or len(shape) > MAX_ARRAY_DIMS
        or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape)
    ):
        raise ProtocolError(f"array shape {quote(shape)} is malformed")
    if not isinstance(raw, bytes):
        raise ProtocolError("array data is not bytes")
    dt = np.dtype(dtype)
    # Python ints: an int64 product of a hostile shape wraps around (and could match len(raw)).
    expected = dt.itemsize * math.prod(shape)
    if expected != len(raw):
        raise ProtocolError(f"array of shape {shape} {dtype} needs {expected} bytes, got {len(raw)}")
    try:
        return np.frombuffer(raw, dtype=dt).reshape(shape).copy()
    except ValueError as exc:  # e.g. an empty array with a dimension beyond numpy's limit
        raise ProtocolError(f"array of shape {shape} {dtype} cannot be built: {exc}") from None


def encode(msg: Message, seq: int = 0, t: float = 0.0) -> bytes:
    """The message as msgpack bytes of {type, seq, t, body}; ProtocolError if a field does not fit its type."""
    body = encode_body(msg)
    return envelope_head(msg.TYPE, seq, t) + body


def encode_body(msg: Message) -> bytes:
    """The msgpack bytes of a message's body alone, checked as a receiver would check them.

    With `envelope_head`, a message sent on several links is encoded once and stamped per link.
    """
    if not isinstance(msg, Message) or not msg.TYPE:
        raise ProtocolError(f"{type(msg).__name__} is not a registered message")
    # The receiver's own checks: never send what every receiver must refuse (e.g. an array in an Any field).
    # Built and checked in one cheap pass; what that pass cannot vouch for gets the full check and its error.
    try:
        body = checked_plain(msg)
    except Unfit:
        body = to_plain(msg)
        from_plain(type(msg), body, msg.TYPE)
    try:
        return _pack_arrays(body) if _has_arrays(type(msg)) else _pack(body)
    except ProtocolError:
        raise
    except Exception as exc:
        raise ProtocolError(f"cannot encode {msg.TYPE}: {exc}") from None


def envelope_head(name: str, seq: int, t: float) -> bytes:
    """The envelope up to its body: `envelope_head(...) + encode_body(msg)` is the map {type, seq, t, body}.

    A msgpack map is its entries one after the other, so this is byte for byte what packing the whole map gives.
    """
    if isinstance(seq, bool) or not isinstance(seq, Integral) or isinstance(t, bool) or not isinstance(t, Real):
        raise ProtocolError(f"cannot encode {name}: seq must be an int and t a number, got {seq!r}, {t!r}")
    try:
        # One packb: the entries packed as an array of 6, the array's 1-byte head (0x96) dropped.
        entries = msgpack.packb(("type", name, "seq", int(seq), "t", float(t)))[1:]
        return b"\x84" + entries + _BODY_KEY  # 0x84: a map of 4 entries
    except OverflowError:
        raise ProtocolError(f"cannot encode {name}: seq {seq} is outside msgpack's 64-bit range") from None


def decode(data: bytes) -> Envelope:
    """The Envelope in `data`; ProtocolError naming the fault if anything is malformed."""
    try:
        raw = msgpack.unpackb(data, ext_hook=_ext_hook, raw=False, strict_map_key=True)
    except ProtocolError:
        raise
    except Exception as exc:
        raise ProtocolError(f"not a msgpack message: {type(exc).__name__}: {exc}") from None
    if not isinstance(raw, dict):
        raise ProtocolError(f"message is a {type(raw).__name__}, not a map")
    missing = {"type", "seq", "t", "body"} - raw.keys()
    if missing:
        raise ProtocolError(f"message lacks {sorted(missing)}")
    if len(raw) != 4:
        # sorted by their quotes: keys may mix str and bytes, which do not sort together
        extra = sorted(set(raw) - {"type", "seq", "t", "body"}, key=quote)
        raise ProtocolError(f"message has unknown keys {quote(extra)}")
    name, seq, t = raw["type"], raw["seq"], raw["t"]
    if not isinstance(name, str):
        raise ProtocolError(f"message type is a {type(name).__name__}, not a str")
    if not isinstance(seq, int) or isinstance(seq, bool):
        raise ProtocolError(f"{quote(name)}: seq is not an int")
    if not isinstance(t, (int, float)) or isinstance(t, bool):
        raise ProtocolError(f"{quote(name)}: t is not a number")
    cls = message_class(name)
    return Envelope(seq, float(t), message_from_plain(cls, raw["body"], name))
