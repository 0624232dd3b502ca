"""The body link's codec: its messages round-trip, and what a hostile peer sends only ever raises ProtocolError.

The world's side of the same hostility (a clean Error, the world serving on) is in test_world_server.py.
"""

from __future__ import annotations

import dataclasses

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from player.remote_body import parse_body_address
from protocol import body_link
from protocol.body_link import MAX_FRAME, BodyFrame, BodyTargets, Claim, Claimed, RobotLink, WorldStatus
from protocol.codec import decode, encode
from protocol.errors import ProtocolError
from protocol.framing import HEADER, FrameReader, FramingError, Outgoing
from protocol.messages import JointTargets, LinePercept, LinePercepts, Percept, Percepts, SensorFrame
from protocol.robot import NUM_JOINTS
from protocol.schema import values_equal
from tests.test_protocol import message_strategy

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
LINK_MESSAGES = (Claim, Claimed, BodyFrame, BodyTargets, RobotLink, WorldStatus)


def camera_frame(frame: int = 7) -> BodyFrame:
    """A full camera frame as the world sends it: the 208 x 160 YUV image, 18 joints, the accelerometer."""
    rng = np.random.default_rng(frame)
    image = rng.integers(0, 256, (160, 208, 3), dtype=np.uint8)
    return BodyFrame(
        SensorFrame(frame / 30, frame, image, np.zeros(NUM_JOINTS, np.float32), np.array([0, 0, 9.81], np.float32))
    )


def model_frame(frame: int = 7) -> BodyFrame:
    """A frame of the `--percepts model` world: no image, the sensor model's percepts."""
    sensor = SensorFrame(frame / 30, frame, None, np.zeros(NUM_JOINTS, np.float32), np.zeros(3, np.float32))
    percepts = Percepts(sensor.time, frame, (Percept("ball", "ball", 1.2, 0.3, 0.9),))
    line = LinePercept(0.3, 0.1, 0.9, 0.2, 0.25, 1.4, (0.0, 0.0, 0.0, 0.0), 0, 0.8)
    lines = LinePercepts(sensor.time, frame, (line,))
    return BodyFrame(sensor, percepts, lines)


@pytest.mark.parametrize("msg", [camera_frame(), model_frame()], ids=["camera", "model"])
def test_a_frame_round_trips_and_fits_the_links_maximum(msg: BodyFrame) -> None:
    out = Outgoing.of(msg, 1.5, MAX_FRAME)  # refuses a frame above MAX_FRAME
    wire = out.framed(3, MAX_FRAME)
    (payload,) = FrameReader(MAX_FRAME).feed(wire)
    env = decode(payload)
    assert (env.seq, env.t) == (3, 1.5)
    assert env.message == msg


@pytest.mark.parametrize("cls", LINK_MESSAGES, ids=lambda c: c.TYPE)
@FUZZ
@given(data=st.data())
def test_every_link_message_round_trips(cls: type, data: st.DataObject) -> None:
    msg = data.draw(message_strategy(cls))
    try:
        wire = encode(msg)
    except ProtocolError:
        return  # a value the codec refuses to send (e.g. an int beyond 64 bits): refused, not sent wrong
    assert values_equal(decode(wire).message, msg)


@FUZZ
@given(junk=st.binary(max_size=600))
def test_random_bytes_are_a_protocol_error_or_nothing(junk: bytes) -> None:
    reader = FrameReader(MAX_FRAME)
    try:
        for payload in reader.feed(HEADER.pack(len(junk)) + junk):
            decode(payload)
    except ProtocolError:
        pass


@FUZZ
@given(cut=st.integers(1, 2000))
def test_a_truncated_frame_does_not_decode(cut: int) -> None:
    wire = encode(BodyTargets(5, JointTargets(np.zeros((4, NUM_JOINTS), np.float32), 0.1)))
    with pytest.raises(ProtocolError):
        decode(wire[: max(0, len(wire) - cut)])


def test_a_huge_length_is_refused_before_any_of_it_is_held() -> None:
    reader = FrameReader(MAX_FRAME)
    with pytest.raises(FramingError, match=f"maximum is {MAX_FRAME}"):
        reader.feed(HEADER.pack(2**32 - 1) + b"\x00" * 100)
    assert reader.pending == 0


def body(name: str, fields: dict) -> bytes:
    return msgpack.packb({"type": name, "seq": 0, "t": 0.0, "body": fields}, use_bin_type=True)


@pytest.mark.parametrize(
    ("wire", "names"),
    [
        (body("body_targets", {"frame": "seven", "targets": {"positions": None}}), "frame"),
        (body("claim", {"version": 1, "team": 1}), "number"),
        (body("claim", {"version": 1, "team": 1, "number": 2, "extra": 0}), "extra"),
        (body("body_frame", {"sensor": [1, 2, 3]}), "sensor"),
        (body("no_such_message", {}), "no_such_message"),
    ],
    ids=["wrong-type", "missing-field", "unknown-field", "not-a-map", "unknown-type"],
)
def test_a_wrong_message_is_a_protocol_error_naming_what(wire: bytes, names: str) -> None:
    with pytest.raises(ProtocolError, match=names):
        decode(wire)


def test_targets_of_the_wrong_dtype_are_refused_by_the_codec() -> None:
    """Float64 targets would not decode as the float32 array JointTargets declares: the sender is told."""
    targets = JointTargets(np.zeros((4, NUM_JOINTS), np.float64))
    with pytest.raises(ProtocolError, match="positions"):
        decode(encode(BodyTargets(1, targets)))


def test_the_version_and_limits_are_named_once() -> None:
    assert body_link.BODY_LINK_VERSION >= 1
    assert len(encode(camera_frame())) < MAX_FRAME  # a camera frame fits, with room
    assert dataclasses.fields(Claim)[0].name == "version"  # the version comes with the claim


@pytest.mark.parametrize(
    ("url", "expected"),
    [
        ("tcp://127.0.0.1:55000", ("127.0.0.1", 55000)),
        ("tcp://localhost:1/", ("localhost", 1)),
        ("tcp://[::1]:9", ("::1", 9)),
    ],
)
def test_a_body_address_is_parsed(url: str, expected: tuple[str, int]) -> None:
    assert parse_body_address(url) == expected


@pytest.mark.parametrize("url", ["127.0.0.1:55000", "udp://h:1", "tcp://h", "tcp://h:port", "tcp://:5", "tcp://h:1/x"])
def test_a_bad_body_address_is_refused_naming_it(url: str) -> None:
    with pytest.raises(ValueError, match="--body"):
        parse_body_address(url)
