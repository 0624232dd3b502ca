"""The receive path's one-pass decoders (protocol.plain_decoder, and the codec's reading of an array extension)
against the full checks they stand in for (protocol.schema.from_plain, the extension unpacked): the same message
for every body, valid or not, and the full check's error for every body it refuses."""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import msgpack
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from protocol import codec, plain_decoder
from protocol.codec import ARRAY_DTYPES, ARRAY_EXT
from protocol.errors import ProtocolError
from protocol.plain_decoder import message_from_plain
from protocol.schema import Message, from_plain, to_plain, values_equal
from tests.test_protocol import SETTINGS, any_message, array_strategy, plain_values, wire_values


def both(cls: type[Message], body: Any) -> tuple[Any, Any]:
    """What the one-pass decoder and the full check make of `body`: a message or the error's text, each."""
    answers = []
    for decode in (message_from_plain, from_plain):
        try:
            answers.append(decode(cls, body, "here"))
        except ProtocolError as exc:
            answers.append(f"ProtocolError: {exc}")
    return answers[0], answers[1]


def assert_same(fast: Any, full: Any) -> None:
    assert type(fast) is type(full)
    assert fast == full if isinstance(full, str) else values_equal(to_plain(fast), to_plain(full))


def as_received(msg: Message) -> Any:
    """The body of `msg` as a receiver's msgpack gives it (lists for tuples, arrays as the codec reads them)."""
    return codec.decode(codec.encode(msg)).message


@SETTINGS
@given(msg=any_message)
def test_a_valid_body_decodes_to_the_message_the_full_check_builds(msg: Message) -> None:
    body = msgpack.unpackb(codec.encode_body(msg), ext_hook=codec._ext_hook, raw=False, strict_map_key=True)
    fast, full = both(type(msg), body)
    assert isinstance(full, Message)
    assert_same(fast, full)
    assert_same(plain_decoder._decoder(type(msg))(body), full)  # the one pass took it: no Misfit, no fall-back


@SETTINGS
@given(msg=any_message, data=st.data())
def test_a_body_with_foreign_values_gets_the_full_checks_answer(msg: Message, data: st.DataObject) -> None:
    """Fields swapped for values of other kinds, dropped, or added: the full check's message or its error."""
    body = to_plain(msg)
    names = list(body)
    for _ in range(data.draw(st.integers(1, 3))):
        action = data.draw(st.sampled_from(["swap", "drop", "add"]))
        if action == "add" or not names:
            body[data.draw(st.text(max_size=4))] = data.draw(plain_values)
        elif action == "drop":
            body.pop(data.draw(st.sampled_from(names)), None)
        else:
            body[data.draw(st.sampled_from(names))] = data.draw(wire_values | plain_values)
    fast, full = both(type(msg), body)
    assert_same(fast, full)


def test_a_field_of_the_wrong_type_is_refused_naming_the_field() -> None:
    from protocol.messages import SensorFrame

    body = to_plain(SensorFrame(1.0, 3, None, np.zeros(18, np.float32), np.zeros(3, np.float32)))
    body["frame"] = "three"
    with pytest.raises(ProtocolError, match=r"here\.frame: expected int, got str"):
        message_from_plain(SensorFrame, body, "here")


def test_a_message_holding_others_decodes_each_in_one_pass() -> None:
    from protocol.body_link import BodyFrame
    from protocol.messages import SensorFrame

    image = np.arange(160 * 208 * 3, dtype=np.uint8).reshape(160, 208, 3)
    sent = BodyFrame(SensorFrame(1.0, 3, image, np.ones(18, np.float32), np.zeros(3, np.float32)))
    received = as_received(sent)
    assert received == sent and received.sensor.image.flags.writeable
    assert not np.shares_memory(received.sensor.image, image)


def packed_array(array: np.ndarray) -> bytes:
    """An array's extension payload as the codec sends it."""
    packed = msgpack.packb(array, default=codec._default, use_bin_type=True)
    return msgpack.unpackb(packed, ext_hook=lambda code, data: data)


@SETTINGS
@given(array=st.sampled_from(sorted(ARRAY_DTYPES)).flatmap(lambda dt: array_strategy({"dtype": dt})))
def test_an_array_as_sent_is_read_in_one_pass_to_the_array_sent(array: np.ndarray) -> None:
    got = codec._array_at(packed_array(array))
    assert got is not None and values_equal(got, array) and got.flags.writeable


@SETTINGS
@given(array=array_strategy(None), cut=st.integers(0, 40), byte=st.integers(0, 255))
def test_a_mangled_array_extension_is_left_to_the_full_reading_or_read_as_it_would(
    array: np.ndarray, cut: int, byte: int
) -> None:
    """A byte changed or the payload cut: the one pass gives up (None), or gives what unpacking it gives."""
    data = packed_array(array)
    for mangled in (data[: max(0, len(data) - cut)], data[:cut] + bytes([byte]) + data[cut + 1 :]):
        got = codec._array_at(mangled)
        if got is None:
            continue
        dtype, shape, raw = msgpack.unpackb(mangled, raw=False)
        assert got.dtype == np.dtype(dtype) and list(got.shape) == shape and got.tobytes() == raw


def test_an_array_of_a_big_endian_or_unknown_dtype_is_refused_by_the_full_reading() -> None:
    for dtype in (">f4", "O"):
        data = msgpack.packb([dtype, [1], b"\x00" * 4], use_bin_type=True)
        assert codec._array_at(data) is None
        with pytest.raises(ProtocolError, match="is not allowed"):
            codec._ext_hook(ARRAY_EXT, data)


def test_an_unknown_message_field_is_refused_naming_it() -> None:
    from protocol.messages import Pose2D

    body = dataclasses.asdict(Pose2D(0.0, 1.0, 2.0)) | {"z": 1}
    with pytest.raises(ProtocolError, match=r"here: unknown field\(s\)"):
        message_from_plain(Pose2D, copy.deepcopy(body), "here")
