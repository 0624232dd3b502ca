"""Codec and framing: every registered message round-trips; malformed input only ever raises ProtocolError.

The message strategies are derived from the dataclasses themselves (protocol.schema.field_types and the
array metadata of each field), so a message type added to protocol.messages is covered without a test edit.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from typing import Any

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import protocol.codec as codec
import protocol.messages as pm
from protocol.codec import ARRAY_DTYPES, ARRAY_EXT, MAX_ARRAY_DIMS, Envelope, decode, encode
from protocol.errors import QUOTE_CHARS, TEXT_CHARS, ProtocolError, clip, quote
from protocol.framing import HEADER, FrameReader, FramingError, Outgoing, frame
from protocol.schema import Message, field_types, registry, values_equal
from protocol.throttle import worth_logging

INT64_MIN, UINT64_MAX = -(2**63), 2**64 - 1  # what msgpack can carry
MESSAGE_TYPES = sorted(registry())
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# --- strategies built from the field types ------------------------------------------

ints = st.integers(INT64_MIN, UINT64_MAX)
floats = st.floats(allow_nan=True, allow_infinity=True)
plain_values = st.recursive(
    st.none() | st.booleans() | ints | floats | st.text(max_size=8) | st.binary(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8,
)


def array_strategy(meta: Any) -> st.SearchStrategy[np.ndarray]:
    """Arrays of the field's declared dtype and ndim (any allowed dtype / up to 3 dims if undeclared)."""
    dtype = meta.get("dtype") if meta else None
    ndim = meta.get("ndim") if meta else None
    dtypes = st.just(np.dtype(dtype)) if dtype else st.sampled_from(sorted(ARRAY_DTYPES)).map(np.dtype)
    dims = {"min_dims": ndim, "max_dims": ndim} if ndim is not None else {"min_dims": 0, "max_dims": 3}
    shapes = hnp.array_shapes(min_side=0, max_side=4, **dims)
    return dtypes.flatmap(lambda dt: hnp.arrays(dt, shapes))


def strategy_for(tp: Any, meta: Any = None) -> st.SearchStrategy[Any]:
    """A strategy for values of field type `tp` (see protocol.schema for the supported types)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any:
        return plain_values
    if origin in (typing.Union, types.UnionType):
        return st.one_of([st.none() if a is type(None) else strategy_for(a, meta) for a in args])
    simple = {bool: st.booleans(), int: ints, float: floats, str: st.text(max_size=12), bytes: st.binary(max_size=12)}
    if tp in simple:
        return simple[tp]
    if tp is np.ndarray:
        return array_strategy(meta)
    if isinstance(tp, type) and issubclass(tp, Message):
        return message_strategy(tp)
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        return st.lists(strategy_for(args[0]), max_size=4).map(tuple)
    if origin is tuple:
        return st.tuples(*(strategy_for(a) for a in args))
    if origin is dict:
        return st.dictionaries(strategy_for(args[0]), strategy_for(args[1]), max_size=4)
    raise TypeError(f"no strategy for field type {tp!r}: extend strategy_for with the codec")


def message_strategy(cls: type[Message]) -> st.SearchStrategy[Message]:
    """Messages of class `cls` with every field drawn from its declared type."""
    hints = field_types(cls)
    fields = {f.name: strategy_for(hints[f.name], f.metadata) for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    return st.builds(cls, **fields)


any_message = st.sampled_from(MESSAGE_TYPES).flatmap(lambda name: message_strategy(registry()[name]))


def assert_conforms(tp: Any, value: Any, meta: Any = None, where: str = "") -> None:
    """A decoded value has exactly the Python type its field declares (tuple, not list; float, not int)."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any:
        return
    if origin in (typing.Union, types.UnionType):
        if value is None:
            assert type(None) in args, where
            return
        tp = next(a for a in args if a is not type(None))  # every Optional here has one other type
        origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is np.ndarray:
        assert isinstance(value, np.ndarray) and value.flags.writeable, where  # a copy, not a view of the frame
        if meta and meta.get("dtype"):
            assert value.dtype == np.dtype(meta["dtype"]), where
        return
    if origin is tuple:
        assert type(value) is tuple, where
        item_types = [args[0]] * len(value) if args[-1:] == (Ellipsis,) else list(args)
        for i, (a, v) in enumerate(zip(item_types, value)):
            assert_conforms(a, v, where=f"{where}[{i}]")
        return
    if origin is dict:
        assert type(value) is dict, where
        for k, v in value.items():
            assert_conforms(args[0], k, where=f"{where} key")
            assert_conforms(args[1], v, where=f"{where}[{k!r}]")
        return
    if isinstance(tp, type) and issubclass(tp, Message):
        assert type(value) is tp, where
        hints = field_types(tp)
        for f in dataclasses.fields(tp):  # type: ignore[arg-type]
            assert_conforms(hints[f.name], getattr(value, f.name), f.metadata, f"{where}.{f.name}")
        return
    assert type(value) is tp, f"{where}: {type(value).__name__} is not {tp.__name__}"


# --- round trips ------------------------------------------------------------------


def test_every_registered_type_is_covered() -> None:
    """The strategy builder understands every field type of every message (fails loudly on a new kind)."""
    assert len(MESSAGE_TYPES) >= 15
    for name in MESSAGE_TYPES:
        message_strategy(registry()[name])  # builds every field's strategy now, raising TypeError if it cannot


@pytest.mark.parametrize("name", MESSAGE_TYPES)
@SETTINGS
@given(data=st.data(), seq=ints, t=floats)
def test_round_trip(name: str, data: st.DataObject, seq: int, t: float) -> None:
    cls = registry()[name]
    msg = data.draw(message_strategy(cls))
    wire = encode(msg, seq, t)
    env = decode(wire)
    assert isinstance(env, Envelope) and env.type == name
    assert env.message == msg
    assert env.seq == seq and values_equal(env.t, t)
    assert_conforms(cls, env.message)
    assert encode(env.message, env.seq, env.t) == wire  # bit-exact: nothing was rounded or reordered
    assert Outgoing.of(msg, t).framed(seq) == frame(wire), "encoded once, stamped per link: the same bytes"


@SETTINGS
@given(messages=st.lists(any_message, min_size=1, max_size=6), cuts=st.lists(st.integers(0, 1 << 16), max_size=12))
def test_round_trip_through_framing_in_random_chunks(messages: list[Message], cuts: list[int]) -> None:
    stream = b"".join(frame(encode(m, i, float(i))) for i, m in enumerate(messages))
    positions = sorted({c % (len(stream) + 1) for c in cuts} | {0, len(stream)})
    reader = FrameReader()
    payloads: list[bytes] = []
    for start, end in zip(positions, positions[1:]):
        payloads += reader.feed(stream[start:end])
    assert reader.pending == 0
    envelopes = [decode(p) for p in payloads]
    assert [e.message for e in envelopes] == messages
    assert [e.seq for e in envelopes] == list(range(len(messages)))


def test_byte_by_byte_framing() -> None:
    msgs = [pm.Pose2D(1.0, 2.0, 3.0), pm.Error("x", "y" * 300)]
    stream = b"".join(frame(encode(m)) for m in msgs)
    reader = FrameReader()
    out = [p for i in range(len(stream)) for p in reader.feed(stream[i : i + 1])]
    assert [decode(p).message for p in out] == msgs


def test_encoder_normalises_arrays() -> None:
    """Big-endian and non-contiguous arrays travel as little-endian contiguous copies."""
    positions = np.arange(6, dtype=">f4")[::2]
    msg = pm.JointStates(1.0, positions, np.zeros(3, dtype=np.float32))
    got = decode(encode(msg)).message
    assert got.positions.dtype == np.dtype("<f4")
    np.testing.assert_array_equal(got.positions, [0.0, 2.0, 4.0])


@pytest.mark.parametrize("size", [0, 1, 255, 256, 65535, 65536, 208 * 160 * 3])
def test_an_array_travels_as_the_extension_of_dtype_shape_and_bytes_as_msgpack_packs_them(size: int) -> None:
    """The codec packs an array's extension head once per dtype and shape: byte for byte what packing
    [dtype, shape, bytes] gives, at each of msgpack's bin sizes (8, 16 and 32 bits), for arrays sent as they
    lie in memory and for those sent as little-endian contiguous copies."""
    data = np.arange(size, dtype=np.uint8)
    floats = data[: size // 4 * 4].view("<f4")
    masked = np.ma.masked_array(floats, mask=floats > 1)  # a subclass: sent as its data, a plain copy
    for arr in (data.reshape(1, size), data.reshape(1, size).T, floats, floats.astype(">f4"), floats[::2], masked):
        sent = np.ascontiguousarray(arr).astype(arr.dtype.newbyteorder("<"))
        expected = array_ext(sent.dtype.str, list(sent.shape), sent.tobytes())
        for _ in range(2):  # the second time from the kept head
            assert codec._default(arr) == expected
    image = pm.ClassifiedImage(1.0, 2, data.reshape(1, size))
    reference = msgpack.packb({"time": 1.0, "frame": 2, "image": array_ext("|u1", [1, size], data.tobytes())})
    assert codec.encode_body(image) == reference


def test_a_message_that_fails_to_encode_leaves_nothing_in_the_threads_packer() -> None:
    """The codec keeps one msgpack Packer per thread: an error half-way through a body leaves nothing behind."""
    good = pm.JointStates(1.0, np.zeros(3, np.float32), np.ones(3, np.float32))
    before = codec.encode_body(good)
    with pytest.raises(ProtocolError, match="64-bit range"):
        codec.encode_body(pm.CommandResult(1, True, value=[1, 2**70]))
    assert codec.encode_body(good) == before
    assert before == msgpack.packb(
        {"time": 1.0, "positions": F32_3, "targets": array_ext("<f4", [3], np.ones(3, np.float32).tobytes())},
        use_bin_type=True,
    )


def test_defaults_fill_missing_optional_fields() -> None:
    body = {"id": 3, "name": "stand"}
    got = decode(msgpack.packb({"type": "command", "seq": 1, "t": 2, "body": body})).message
    assert got == pm.Command(3, "stand", {})
    assert decode(envelope("hello", {"protocol_version": 1, "role": "station"})).message == pm.Hello(1, "station")


def test_an_estimate_names_the_goal_its_team_defends_and_an_old_logs_estimate_is_the_yellow_teams() -> None:
    old = {"time": 1.0, "x": 0.5, "y": 0.0, "theta": 0.0, "confidence": 0.9, "localizer": "sloc"}
    assert decode(envelope("pose_estimate", old)).message.defending == "yellow"  # logged before the field existed
    sky = pm.PoseEstimate(1.0, 0.5, 0.0, 0.0, 0.9, "sloc", "skyblue")
    assert decode(encode(sky)).message.defending == "skyblue"


# --- malformed input ----------------------------------------------------------------


def envelope(type_: Any, body: Any, **extra: Any) -> bytes:
    """Hand-made wire bytes, bypassing the encoder's checks."""
    return msgpack.packb({"type": type_, "seq": 0, "t": 0.0, "body": body, **extra}, use_bin_type=True)


def array_ext(dtype: Any, shape: Any, raw: Any) -> msgpack.ExtType:
    return msgpack.ExtType(ARRAY_EXT, msgpack.packb([dtype, shape, raw], use_bin_type=True))


POSE = {"x": 1.0, "y": 2.0, "theta": 3.0}
F32_3 = array_ext("<f4", [3], bytes(12))


def joint_states(positions: Any) -> bytes:
    return envelope("joint_states", {"time": 0.0, "positions": positions, "targets": F32_3})


MALFORMED = {
    "empty": (b"", "msgpack"),
    "not msgpack": (b"\xc1\xc1\xc1", "msgpack"),
    "trailing bytes": (envelope("pose2d", POSE) + b"\x00", "msgpack"),
    "not a map": (msgpack.packb([1, 2, 3]), "not a map"),
    "missing envelope key": (msgpack.packb({"type": "pose2d", "seq": 0, "body": POSE}), r"lacks \['t'\]"),
    "extra envelope key": (envelope("pose2d", POSE, extra=1), "unknown keys.*extra"),
    "extra str and bytes keys": (
        msgpack.packb({"type": "pose2d", "seq": 0, "t": 0.0, "body": POSE, "a": 1, b"b": 2}, use_bin_type=True),
        "unknown keys",
    ),
    "int map key": (msgpack.packb({1: 2}), "msgpack"),
    "type not str": (envelope(7, POSE), "type is a int"),
    "unknown type": (envelope("no_such_message", POSE), "unknown message type 'no_such_message'"),
    "seq not int": (msgpack.packb({"type": "pose2d", "seq": "1", "t": 0.0, "body": POSE}), "seq"),
    "seq bool": (msgpack.packb({"type": "pose2d", "seq": True, "t": 0.0, "body": POSE}), "seq"),
    "t not number": (msgpack.packb({"type": "pose2d", "seq": 0, "t": "now", "body": POSE}), "t is not a number"),
    "body not map": (envelope("pose2d", [1.0, 2.0, 3.0]), "expected a map of fields"),
    "missing field": (envelope("pose2d", {"x": 1.0, "y": 2.0}), "pose2d: missing field 'theta'"),
    "extra field": (envelope("pose2d", {**POSE, "z": 0.0}), r"pose2d: unknown field\(s\) \['z'\]"),
    "int for str": (envelope("hello", {"protocol_version": 1, "role": 5}), "hello.role: expected str, got int"),
    "str for float": (envelope("pose2d", {**POSE, "x": "1.0"}), "pose2d.x: expected float, got str"),
    "bool for int": (envelope("hello", {"protocol_version": True, "role": "s"}), "protocol_version: expected int"),
    "bool for float": (envelope("pose2d", {**POSE, "y": False}), "pose2d.y: expected float, got bool"),
    "int for bool": (envelope("command_result", {"id": 1, "ok": 1}), "command_result.ok: expected bool"),
    "bytes for str": (envelope("error", {"code": b"x", "text": "t"}), "error.code: expected str, got bytes"),
    "float for int": (envelope("command", {"id": 1.5, "name": "n"}), "command.id: expected int, got float"),
    "None for required": (envelope("pose2d", {**POSE, "theta": None}), "pose2d.theta: expected float"),
    "nested wrong type": (envelope("odometry", {"time": 0.0, "pose": 5}), "odometry.pose: expected a map"),
    "nested missing field": (envelope("odometry", {"time": 0.0, "pose": {"x": 1.0}}), "odometry.pose: missing"),
    "tuple too short": (
        envelope("ground_truth", {"time": 0.0, "robot": POSE, "robot_height": 0.1, "robot_roll": 0.0,
                                  "robot_pitch": 0.0, "ball": [1.0, 2.0], "ball_velocity": [0.0, 0.0, 0.0]}),
        "ground_truth.ball: expected 3 items, got 2",
    ),
    "tuple item wrong": (
        envelope("welcome", {"protocol_version": 1, "name": "p", "team": 1, "number": 2, "streams": ["a", 3],
                             "commands": []}),
        r"welcome.streams\[1\]: expected str",
    ),
    "dict value wrong": (envelope("subscribe", {"streams": {"odometry": "fast"}}), r"subscribe.streams\['odometry'\]"),
    "dict bytes key": (envelope("subscribe", {"streams": {b"odometry": 1.0}}), "subscribe.streams key: expected str"),
    "array for plain": (envelope("command_result", {"id": 1, "ok": True, "value": F32_3}), "not a plain value"),
    "list for array": (joint_states([0.0, 1.0, 2.0]), "joint_states.positions: expected an array, got list"),
    "wrong dtype": (joint_states(array_ext("<f8", [3], bytes(24))), "expected dtype float32, got float64"),
    "wrong ndim": (joint_states(array_ext("<f4", [1, 3], bytes(12))), "expected 1 dimensions, got 2"),
    "byte count short": (joint_states(array_ext("<f4", [3], bytes(11))), "needs 12 bytes, got 11"),
    "byte count long": (joint_states(array_ext("<f4", [3], bytes(13))), "needs 12 bytes, got 13"),
    "wrapping shape": (joint_states(array_ext("|u1", [2**32, 2**32], b"")), "needs 18446744073709551616 bytes"),
    "huge empty shape": (joint_states(array_ext("|u1", [0, 2**63], b"")), "cannot be built"),
    "object dtype": (joint_states(array_ext("|O", [1], bytes(8))), "dtype '|O' is not allowed"),
    "big-endian dtype": (joint_states(array_ext(">f4", [3], bytes(12))), "dtype '>f4' is not allowed"),
    "dtype not str": (joint_states(array_ext(4, [3], bytes(12))), "dtype 4 is not allowed"),
    "negative dim": (joint_states(array_ext("<f4", [-3], b"")), "shape.*malformed"),
    "bool dim": (joint_states(array_ext("<f4", [True], bytes(4))), "shape.*malformed"),
    "too many dims": (joint_states(array_ext("|u1", [1] * (MAX_ARRAY_DIMS + 1), b"\x00")), "shape.*malformed"),
    "shape not list": (joint_states(array_ext("<f4", 3, bytes(12))), "shape.*malformed"),
    "data not bytes": (joint_states(array_ext("<f4", [0], "")), "array data is not bytes"),
    "array ext not a triple": (joint_states(msgpack.ExtType(ARRAY_EXT, msgpack.packb([1, 2]))), "malformed array"),
    "array ext not msgpack": (joint_states(msgpack.ExtType(ARRAY_EXT, b"\xc1")), "malformed array"),
    "unknown ext code": (joint_states(msgpack.ExtType(5, b"abc")), "unknown msgpack extension type 5"),
    "too deep": (b"\x91" * 5000 + b"\xc0", "msgpack"),
}


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_malformed_input_is_a_protocol_error_naming_the_fault(name: str) -> None:
    data, pattern = MALFORMED[name]
    with pytest.raises(ProtocolError, match=pattern):
        decode(data)


@SETTINGS
@given(msg=any_message)
def test_every_truncation_of_a_valid_encoding_is_refused(msg: Message) -> None:
    wire = encode(msg)
    for end in range(len(wire)):
        with pytest.raises(ProtocolError):
            decode(wire[:end])


@pytest.mark.parametrize(
    "msg, pattern",
    [
        (pm.Pose2D("1", 2.0, 3.0), "pose2d.x: expected float, got str"),
        (pm.Hello(1, "station", token=3), "hello.token"),  # type: ignore[arg-type]
        (pm.JointTargets(np.zeros((4, 3))), "expected dtype float32, got float64"),
        (pm.JointTargets(np.zeros(3, dtype=np.float32)), "expected 2 dimensions"),
        (pm.CommandResult(1, True, value=np.zeros(2)), "not a plain value"),
        (pm.CommandResult(1, True, value=object()), "not a plain value"),
        (pm.CommandResult(1, True, value=2**64), "outside msgpack's 64-bit range"),
        (pm.Subscribe({"x": 1j}), r"subscribe.streams\['x'\]"),  # type: ignore[dict-item]
    ],
)
def test_encoder_refuses_what_every_receiver_must_refuse(msg: Message, pattern: str) -> None:
    with pytest.raises(ProtocolError, match=pattern):
        encode(msg)


@pytest.mark.parametrize("seq, t", [(None, 0.0), (True, 0.0), (0, "now"), (1.5, 0.0)])
def test_encoder_refuses_bad_envelope_values(seq: Any, t: Any) -> None:
    with pytest.raises(ProtocolError, match="seq must be an int"):
        encode(pm.Pose2D(0.0, 0.0, 0.0), seq, t)


def test_encoder_refuses_non_messages() -> None:
    with pytest.raises(ProtocolError, match="not a registered message"):
        encode({"x": 1})  # type: ignore[arg-type]


# --- framing limits -----------------------------------------------------------------


def test_oversized_frame_is_refused_from_its_header_alone() -> None:
    reader = FrameReader(max_frame=1000)
    assert reader.feed(HEADER.pack(1000)[:3]) == []  # an incomplete header is just pending
    with pytest.raises(ProtocolError, match="frame of 1001 bytes, maximum is 1000"):
        reader.feed(HEADER.pack(1001)[3:])  # refused before any of the 1001 bytes arrive
    with pytest.raises(ProtocolError, match="exceeds the maximum of 10"):
        frame(b"x" * 11, max_frame=10)
    assert frame(b"x" * 10, max_frame=10) == HEADER.pack(10) + b"x" * 10


def test_frames_after_an_oversized_one_are_never_returned() -> None:
    reader = FrameReader(max_frame=16)
    good = frame(encode(pm.Error("a", "b")), max_frame=1 << 10)
    with pytest.raises(ProtocolError):
        reader.feed(HEADER.pack(1 << 31) + good)
    with pytest.raises(ProtocolError):  # the stream is out of step for good: the link must close
        reader.feed(b"")


def test_after_an_oversized_header_the_reader_holds_nothing() -> None:
    reader = FrameReader(max_frame=1000)
    good = frame(encode(pm.Error("a", "b")))
    assert reader.feed(good + HEADER.pack(1 << 30) + b"junk") == [good[HEADER.size :]], "what came before stands"
    assert reader.pending == 0
    for _ in range(64):  # a megabyte at a time, as a hostile peer would go on
        with pytest.raises(FramingError, match=f"frame of {1 << 30} bytes, maximum is 1000"):
            reader.feed(b"\x00" * (1 << 20))
        assert reader.pending == 0, "memory stays bounded by the maximum frame"


# --- what a peer sent, quoted in a fault -----------------------------------------------------

MB = 1 << 20
HUGE = "x" * MB  # a peer's name as long as a frame may carry


def test_a_peers_value_is_quoted_in_a_few_dozen_characters() -> None:
    assert quote("ping") == "'ping'" and quote(["a", "b"]) == "['a', 'b']", "short values stay whole"
    for value in (HUGE, HUGE.encode(), b"\x00" * MB, [HUGE] * 1000, {HUGE: HUGE}, list(range(100_000))):
        text = quote(value)
        assert len(text) <= QUOTE_CHARS + 10 and "..." in text, text
    assert clip("y" * 5000) == "y" * TEXT_CHARS + "...(cut)" and clip("short") == "short"


@pytest.mark.parametrize(
    "data",
    [
        envelope(HUGE, POSE),
        envelope("pose2d", {**POSE, HUGE: 0.0}),
        envelope("pose2d", POSE, **{HUGE: 1}),
        envelope("subscribe", {"streams": {HUGE: "fast"}}),
        envelope("command_result", {"id": 1, "ok": True, "value": {HUGE: array_ext("<f4", [3], bytes(12))}}),
        msgpack.packb({"type": HUGE, "seq": "one", "t": 0.0, "body": {}}),
        joint_states(array_ext(HUGE, [3], bytes(12))),
        joint_states(array_ext("<f4", [HUGE], bytes(12))),
    ],
    ids=["type", "field", "envelope key", "map key", "nested key", "type of a bad seq", "dtype", "shape"],
)
def test_a_fault_quotes_a_megabyte_of_a_peers_bytes_in_a_short_text(data: bytes) -> None:
    with pytest.raises(ProtocolError) as fault:
        decode(data)
    assert len(str(fault.value)) < 400, f"the fault echoes {len(str(fault.value))} characters of what the peer sent"


def test_a_flood_is_logged_at_the_1st_2nd_4th_8th_event() -> None:
    assert [n for n in range(0, 200) if worth_logging(n)] == [1, 2, 4, 8, 16, 32, 64, 128]


def test_a_player_status_from_before_the_refused_counter_still_decodes() -> None:
    body = {"time": 1.0, "frame": 30, "camera_fps": 30.0, "real_time_factor": 1.0, "core_ms": 2.0, "crashes": 0,
            "dropped": 0, "stations": 1}
    old = msgpack.packb({"type": pm.PlayerStatus.TYPE, "seq": 0, "t": 0.0, "body": body})
    assert decode(old).message == pm.PlayerStatus(1.0, 30, 30.0, 1.0, 2.0, 0, 0, 1, refused=0)


def test_empty_frame_decodes_to_a_protocol_error() -> None:
    (payload,) = FrameReader().feed(HEADER.pack(0))
    with pytest.raises(ProtocolError):
        decode(payload)


# --- fuzzing ------------------------------------------------------------------------


def decode_or_refuse(data: bytes) -> None:
    """decode() may succeed or raise ProtocolError; anything else fails the test."""
    try:
        env = decode(data)
    except ProtocolError as exc:
        assert str(exc), "a ProtocolError must say what is wrong"
        return
    assert isinstance(env.message, Message)


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=256))
def test_fuzz_random_bytes(data: bytes) -> None:
    decode_or_refuse(data)


MUTATIONS = ["flip", "set", "insert", "delete", "truncate"]
mutation = st.tuples(st.sampled_from(MUTATIONS), st.integers(0), st.integers(0, 255))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(msg=any_message, mutations=st.lists(mutation, min_size=1, max_size=5))
def test_fuzz_byte_mutations_of_valid_encodings(msg: Message, mutations: list[tuple[str, int, int]]) -> None:
    data = bytearray(encode(msg))
    for op, pos, byte in mutations:
        i = pos % (len(data) + 1)
        if op == "insert":
            data.insert(i, byte)
        elif op == "truncate":
            del data[i:]
        elif i < len(data):
            if op == "flip":
                data[i] ^= 1 << (byte % 8)
            elif op == "set":
                data[i] = byte
            else:
                del data[i]
    decode_or_refuse(bytes(data))


def _raw_ext(code: int, data: bytes) -> msgpack.ExtType:
    return msgpack.ExtType(code, data)


def _replace_node(tree: Any, path: list[int], new: Any) -> Any:
    """`tree` with the node reached by following `path` (indices into lists / map items) replaced by `new`."""
    if not path or not isinstance(tree, (list, dict)) or not tree:
        return new
    i, rest = path[0], path[1:]
    if isinstance(tree, list):
        i %= len(tree)
        return [_replace_node(v, rest, new) if k == i else v for k, v in enumerate(tree)]
    keys = list(tree)
    key = keys[i % len(keys)]
    return {k: (_replace_node(v, rest, new) if k == key else v) for k, v in tree.items()}


wire_values = plain_values | st.builds(array_ext, st.sampled_from(sorted(ARRAY_DTYPES) + [">f4", "O"]),
                                       st.lists(st.integers(-1, 4), max_size=3), st.binary(max_size=16))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(msg=any_message, path=st.lists(st.integers(0, 50), max_size=4), new=wire_values)
def test_fuzz_structural_mutations_of_valid_encodings(msg: Message, path: list[int], new: Any) -> None:
    """Swap one node of a valid message tree for another value: the schema checks must catch it, or accept it."""
    tree = msgpack.unpackb(encode(msg), ext_hook=_raw_ext, raw=False)
    decode_or_refuse(msgpack.packb(_replace_node(tree, path, new), use_bin_type=True))


def test_a_sensor_frame_of_an_old_log_still_decodes_without_its_retired_odometry() -> None:
    """SensorFrame.odometry (computed from the simulator's truth) is gone; frames recorded with it still decode."""
    frame = pm.SensorFrame(1.5, 45, None, np.zeros(18, np.float32), np.array([0.0, 0.0, 9.81], np.float32))
    assert "odometry" not in {f.name for f in dataclasses.fields(frame)}
    raw = msgpack.unpackb(encode(frame, seq=3, t=0.0), raw=False)
    raw["body"]["odometry"] = {"x": 0.1, "y": -0.2, "theta": 0.3}  # as the old SimBody sent it
    old = msgpack.packb(raw, use_bin_type=True)
    assert decode(old).message == frame
    raw["body"]["odometer"] = 1.0  # a field never known is still refused by name
    with pytest.raises(ProtocolError, match=r"unknown field\(s\) \['odometer'\]"):
        decode(msgpack.packb(raw, use_bin_type=True))
