"""The send path's one-pass check (protocol.checked_plain) against the full one it stands in for
(protocol.schema's to_plain, then from_plain): the same bytes for every valid message, and nothing let through
that the full check refuses, on messages whose fields hold values of any type."""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import msgpack
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import protocol.messages as pm
from protocol import codec
from protocol.checked_plain import Unfit, checked_plain
from protocol.codec import encode_body
from protocol.errors import ProtocolError
from protocol.schema import Message, from_plain, to_plain
from tests.test_protocol import SETTINGS, any_message, array_strategy, plain_values

# Values of every kind, each likely wrong for some field: numpy scalars, arrays, tuples, messages, objects.
foreign_values = st.one_of(
    plain_values,
    st.integers(-5, 5).map(np.int64),
    st.floats(-1, 1).map(np.float32),
    st.booleans().map(np.bool_),
    st.just(np.longdouble(1)),  # item() gives a numpy scalar back: refused, not recursed on
    st.just(np.clongdouble(1)),
    array_strategy(None),
    st.lists(st.floats(-1, 1), max_size=3).map(tuple),
    st.just(pm.Pose2D(0.0, 1.0, 2.0)),
    st.just(object()),
    st.dictionaries(st.integers(0, 3), st.none(), max_size=2),
)


def packed(body: Any) -> bytes:
    return msgpack.packb(body, default=lambda a: (str(a.dtype), a.shape, a.tobytes()), use_bin_type=True)


def full_check(msg: Message) -> Any:
    """The body as the codec built and checked it before: to_plain, then a receiver's from_plain."""
    body = to_plain(msg)
    from_plain(type(msg), body, msg.TYPE)
    return body


@SETTINGS
@given(msg=any_message)
def test_a_valid_message_gets_the_bytes_to_plain_gives(msg: Message) -> None:
    assert packed(checked_plain(msg)) == packed(to_plain(msg))


@SETTINGS
@given(msg=any_message, data=st.data())
def test_nothing_the_full_check_refuses_passes_the_one_pass_check(msg: Message, data: st.DataObject) -> None:
    fields = dataclasses.fields(msg)  # type: ignore[arg-type]
    if not fields:
        return
    msg = copy.copy(msg)
    for f in data.draw(st.lists(st.sampled_from(fields), min_size=1, max_size=3)):
        object.__setattr__(msg, f.name, data.draw(foreign_values))  # past __post_init__: what a bug could build
    try:
        body = checked_plain(msg)
    except Unfit:
        return
    assert packed(body) == packed(full_check(msg))  # raises ProtocolError if the one pass let a bad value by


def nested(depth: int) -> Any:
    value: Any = 1
    for _ in range(depth):
        value = [value]
    return value


@pytest.mark.parametrize(
    "msg, pattern",
    [
        (pm.CommandResult(1, True, value={"image": np.zeros(2)}), r"command_result.value\['image'\]: ndarray is not"),
        (pm.CommandResult(1, True, value={1: "one"}), "map keys must be str"),
        (pm.CommandResult(1, True, value=nested(33)), "nested too deeply"),
        (pm.Pose2D(0.0, np.float64(1.0), "2"), "pose2d.theta: expected float, got str"),  # type: ignore[arg-type]
        (pm.Subscribe({"x": np.zeros(1)}), r"subscribe.streams\['x'\]: expected float, got ndarray"),  # type: ignore[dict-item]
    ],
)
def test_a_message_every_receiver_refuses_is_refused_at_send_with_the_full_checks_error(
    msg: Message, pattern: str
) -> None:
    with pytest.raises(Unfit):
        checked_plain(msg)
    with pytest.raises(ProtocolError, match=pattern):
        encode_body(msg)


def test_what_the_one_pass_cannot_vouch_for_but_a_receiver_takes_is_sent_as_before() -> None:
    msg = pm.CommandResult(1, True, value={"pose": pm.Pose2D(0.0, 1.0, 2.0)})  # a message in an Any field: a map
    with pytest.raises(Unfit):
        checked_plain(msg)
    assert encode_body(msg) == msgpack.packb(to_plain(msg), use_bin_type=True)
    deepest = pm.CommandResult(1, True, value=nested(32))  # as deep as a receiver takes
    assert checked_plain(deepest) == to_plain(deepest)


def test_no_message_has_a_field_the_receiver_cannot_pass_by_keyword() -> None:
    """The one-pass check does not rehearse the receiver's cls(**values): an init=False field would break it."""
    import dataclasses

    import protocol.messages  # noqa: F401  (registers every message)
    from protocol.schema import registry

    fixed = [f"{cls.__name__}.{f.name}" for cls in registry().values() for f in dataclasses.fields(cls) if not f.init]
    assert not fixed, fixed


@SETTINGS
@given(msg=any_message)
def test_a_body_with_arrays_packs_to_the_bytes_one_packing_gives(msg: Message) -> None:
    """codec's array path (each array's data copied once) against one msgpack packing of the whole body."""
    body = to_plain(msg)
    assert codec._pack_arrays(body) == codec._pack(body)


@pytest.mark.parametrize("size", [*range(20), 240, 250, 256, 300, 65530, 65536, 100_000])
def test_an_array_of_any_size_and_layout_packs_as_msgpack_packs_its_extension(size: int) -> None:
    data = np.arange(size, dtype=np.uint8)
    for value in (data, data[::2], data.astype(">u2"), data.reshape(1, -1).T, np.asarray(size, "<f8")):
        body = {"time": 1.5, "image": value, "frame": 3}
        assert codec._pack_arrays(body) == codec._pack(body), (value.dtype, value.shape)
