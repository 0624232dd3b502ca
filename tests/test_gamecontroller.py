"""GameController packets (v18 control, v4 return) against byte vectors written out by hand from the layout
table in reference/GAMECONTROLLER.md, and our team messages (at most 128 bytes).

The vectors are built field by field at explicit offsets with explicit little-endian writes, deliberately
not with struct format strings, so that a wrong format string in protocol.gamecontroller cannot agree
with a wrong test.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from protocol.errors import ProtocolError
from protocol.gamecontroller import (
    CONTROL_SIZE,
    MAX_PLAYERS,
    RETURN_SIZE,
    ControlPacket,
    ReturnPacket,
    RobotInfo,
    TeamInfo,
    pack_control,
    pack_return,
    unpack_control,
    unpack_return,
)
from protocol.schema import values_equal
from protocol.teammessage import MAX_SIZE, TeamMessage, pack_team_message, unpack_team_message

# --- hand-written little-endian writers ----------------------------------------------


def put_u8(buf: bytearray, offset: int, value: int) -> None:
    assert 0 <= value <= 0xFF
    buf[offset] = value


def put_u16(buf: bytearray, offset: int, value: int) -> None:
    assert 0 <= value <= 0xFFFF
    buf[offset] = value & 0xFF
    buf[offset + 1] = value >> 8


def put_i16(buf: bytearray, offset: int, value: int) -> None:
    assert -0x8000 <= value <= 0x7FFF
    put_u16(buf, offset, value & 0xFFFF)  # two's complement


def put_f32(buf: bytearray, offset: int, value: float) -> None:
    buf[offset : offset + 4] = np.array(value, dtype="<f4").tobytes()


def test_writers_themselves() -> None:
    buf = bytearray(8)
    put_i16(buf, 0, -5)
    put_u16(buf, 2, 300)
    put_f32(buf, 4, 1500.0)  # 0x44BB8000
    assert bytes(buf) == bytes([0xFB, 0xFF, 0x2C, 0x01, 0x00, 0x80, 0xBB, 0x44])


# --- control packet v18 ----------------------------------------------------------------

TEAM_A = TeamInfo(
    team_number=42, field_player_colour=1, goalkeeper_colour=2, goalkeeper=3, score=4, penalty_shot=5,
    single_shots=0x1234, message_budget=1200,
    players=tuple(RobotInfo(penalty=k % 16, secs_till_unpenalised=10 + k) for k in range(MAX_PLAYERS)),
)
TEAM_B = TeamInfo(
    team_number=7, field_player_colour=9, goalkeeper_colour=8, goalkeeper=1, score=0, penalty_shot=0,
    single_shots=0xBEEF, message_budget=0xFFFF,
    players=tuple(RobotInfo(15 if k == 19 else 0, 255 if k == 19 else 0) for k in range(MAX_PLAYERS)),
)
CONTROL = ControlPacket(
    packet_number=0xA5, players_per_team=7, competition_phase=1, competition_type=1, game_phase=2, state=3,
    set_play=4, first_half=0, kicking_team=42, secs_remaining=-5, secondary_time=300, teams=(TEAM_A, TEAM_B),
)


def put_team(buf: bytearray, base: int, t: TeamInfo) -> None:
    """TeamInfo, 50 bytes: six u8, two u16, then 20 x {penalty u8, secsTillUnpenalised u8}."""
    put_u8(buf, base + 0, t.team_number)
    put_u8(buf, base + 1, t.field_player_colour)
    put_u8(buf, base + 2, t.goalkeeper_colour)
    put_u8(buf, base + 3, t.goalkeeper)
    put_u8(buf, base + 4, t.score)
    put_u8(buf, base + 5, t.penalty_shot)
    put_u16(buf, base + 6, t.single_shots)
    put_u16(buf, base + 8, t.message_budget)
    for k, robot in enumerate(t.players):
        put_u8(buf, base + 10 + 2 * k, robot.penalty)
        put_u8(buf, base + 11 + 2 * k, robot.secs_till_unpenalised)


def control_vector() -> bytearray:
    """CONTROL, byte by byte, from the table."""
    buf = bytearray(118)
    buf[0:4] = b"RGme"
    put_u8(buf, 4, 18)  # version
    put_u8(buf, 5, 0xA5)  # packetNumber
    put_u8(buf, 6, 7)  # playersPerTeam
    put_u8(buf, 7, 1)  # competitionPhase: playoff
    put_u8(buf, 8, 1)  # competitionType: most passes
    put_u8(buf, 9, 2)  # gamePhase: overtime
    put_u8(buf, 10, 3)  # state: PLAYING
    put_u8(buf, 11, 4)  # setPlay: kick-in
    put_u8(buf, 12, 0)  # firstHalf: second half
    put_u8(buf, 13, 42)  # kickingTeam
    put_i16(buf, 14, -5)  # secsRemaining (negative in overtime / added time)
    put_i16(buf, 16, 300)  # secondaryTime
    put_team(buf, 18, TEAM_A)
    put_team(buf, 68, TEAM_B)
    return buf


def test_control_vector_layout() -> None:
    vec = control_vector()
    assert len(vec) == CONTROL_SIZE == 118
    assert vec[13:18] == bytes([42, 0xFB, 0xFF, 0x2C, 0x01])
    assert vec[18 + 6 : 18 + 10] == bytes([0x34, 0x12, 0xB0, 0x04])  # singleShots, messageBudget 1200
    assert vec[116:118] == bytes([15, 255])  # team B, player 20


def test_unpack_control_from_hand_built_bytes() -> None:
    packet = unpack_control(bytes(control_vector()))
    assert packet == CONTROL
    assert packet.state_name == "PLAYING"
    assert packet.team(42) == TEAM_A and packet.team(7) == TEAM_B and packet.team(8) is None


def test_pack_control_gives_hand_built_bytes() -> None:
    assert pack_control(CONTROL) == bytes(control_vector())


@pytest.mark.parametrize(
    "edit, pattern",
    [
        (lambda b: b.__setitem__(slice(0, 4), b"RGmf"), "header is b'RGmf'"),
        (lambda b: b.__setitem__(slice(0, 4), b"RGrt"), "header"),
        (lambda b: b.__setitem__(4, 17), "version is 17, expected 18"),
        (lambda b: b.__setitem__(4, 19), "version is 19"),
        (lambda b: b.__delitem__(117), "117 bytes, expected 118"),
        (lambda b: b.append(0), "119 bytes, expected 118"),
        (lambda b: b.clear(), "0 bytes"),
    ],
)
def test_unpack_control_rejects(edit: Callable[[bytearray], object], pattern: str) -> None:
    vec = control_vector()
    edit(vec)
    with pytest.raises(ProtocolError, match=pattern):
        unpack_control(bytes(vec))


@pytest.mark.parametrize(
    "packet",
    [
        dataclasses.replace(CONTROL, packet_number=256),
        dataclasses.replace(CONTROL, secs_remaining=40000),
        dataclasses.replace(CONTROL, teams=(TEAM_A,)),
        dataclasses.replace(CONTROL, teams=(TEAM_A, TEAM_B, TEAM_A)),
        dataclasses.replace(CONTROL, teams=(TEAM_A, dataclasses.replace(TEAM_B, players=TEAM_B.players[:19]))),
        dataclasses.replace(CONTROL, teams=(TEAM_A, dataclasses.replace(TEAM_B, message_budget=-1))),
    ],
)
def test_pack_control_rejects_what_does_not_fit(packet: ControlPacket) -> None:
    with pytest.raises(ProtocolError):
        pack_control(packet)


u8s = st.integers(0, 255)
robots = st.builds(RobotInfo, u8s, u8s)
teams = st.builds(
    TeamInfo, u8s, u8s, u8s, u8s, u8s, u8s, st.integers(0, 0xFFFF), st.integers(0, 0xFFFF),
    st.lists(robots, min_size=MAX_PLAYERS, max_size=MAX_PLAYERS).map(tuple),
)
controls = st.builds(
    ControlPacket, u8s, u8s, u8s, u8s, u8s, u8s, u8s, u8s, u8s, st.integers(-0x8000, 0x7FFF),
    st.integers(-0x8000, 0x7FFF), st.tuples(teams, teams),
)


@settings(max_examples=200, deadline=None)
@given(controls)
def test_control_round_trip(packet: ControlPacket) -> None:
    data = pack_control(packet)
    assert len(data) == 118 and data[:5] == b"RGme\x12"
    assert unpack_control(data) == packet


@settings(max_examples=200, deadline=None)
@given(st.binary(min_size=113, max_size=113))
def test_any_body_with_right_header_version_and_length_decodes(body: bytes) -> None:
    data = b"RGme\x12" + body
    assert pack_control(unpack_control(data)) == data


# --- return packet v4 --------------------------------------------------------------------

RETURN = ReturnPacket(3, 42, True, x=1.5, y=-0.25, theta=0.5, ball_age=2.25, ball_x=0.125, ball_y=-3.0)


def return_vector(*, fallen: int = 1) -> bytearray:
    """RETURN, byte by byte, from the table (pose and ball in millimetres)."""
    buf = bytearray(32)
    buf[0:4] = b"RGrt"
    put_u8(buf, 4, 4)  # version
    put_u8(buf, 5, 3)  # playerNum
    put_u8(buf, 6, 42)  # teamNum
    put_u8(buf, 7, fallen)
    put_f32(buf, 8, 1500.0)  # pose x, mm
    put_f32(buf, 12, -250.0)  # pose y, mm
    put_f32(buf, 16, 0.5)  # pose theta, rad
    put_f32(buf, 20, 2.25)  # ballAge, s
    put_f32(buf, 24, 125.0)  # ball x, mm
    put_f32(buf, 28, -3000.0)  # ball y, mm
    return buf


def test_unpack_return_from_hand_built_bytes() -> None:
    assert len(return_vector()) == RETURN_SIZE == 32
    assert unpack_return(bytes(return_vector())) == RETURN
    assert unpack_return(bytes(return_vector(fallen=0))) == dataclasses.replace(RETURN, fallen=False)


def test_pack_return_gives_hand_built_bytes() -> None:
    assert pack_return(RETURN) == bytes(return_vector())
    assert pack_return(dataclasses.replace(RETURN, fallen=False)) == bytes(return_vector(fallen=0))


def test_default_ball_age_means_never_seen() -> None:
    data = pack_return(ReturnPacket(1, 1))
    assert data[20:24] == np.array(-1.0, dtype="<f4").tobytes()


FLOAT_OFFSETS = (8, 12, 16, 20, 24, 28)


def _edited_return(edit: Callable[[bytearray], object]) -> bytes:
    vec = return_vector()
    edit(vec)
    return bytes(vec)


@pytest.mark.parametrize(
    "data, pattern",
    [
        *[(_edited_return(lambda b, o=o: put_f32(b, o, math.nan)), "NaN") for o in FLOAT_OFFSETS],
        (_edited_return(lambda b: put_f32(b, 8, math.inf)), "NaN"),
        (_edited_return(lambda b: put_f32(b, 28, -math.inf)), "NaN"),
        (_edited_return(lambda b: put_u8(b, 5, 0)), "player 0"),
        (_edited_return(lambda b: put_u8(b, 5, 21)), "player 21"),
        (_edited_return(lambda b: put_u8(b, 7, 2)), "fallen 2"),
        (_edited_return(lambda b: put_u8(b, 7, 255)), "fallen 255"),
        (_edited_return(lambda b: b.__setitem__(slice(0, 4), b"RGme")), "header/version"),
        (_edited_return(lambda b: put_u8(b, 4, 3)), "header/version"),
        (_edited_return(lambda b: put_u8(b, 4, 5)), "header/version"),
        (bytes(return_vector())[:31], "31 bytes, expected 32"),
        (bytes(return_vector()) + b"\x00", "33 bytes, expected 32"),
        (b"", "0 bytes"),
    ],
)
def test_unpack_return_rejects_what_the_gamecontroller_rejects(data: bytes, pattern: str) -> None:
    with pytest.raises(ProtocolError, match=pattern):
        unpack_return(data)


@pytest.mark.parametrize(
    "changes, pattern",
    [
        *[({name: math.nan}, "non-finite") for name in ("x", "y", "theta", "ball_age", "ball_x", "ball_y")],
        ({"x": math.inf}, "non-finite"),
        ({"ball_y": 1e307}, "non-finite"),  # finite in metres, infinite in millimetres
        ({"x": 1e36}, "out of range"),  # finite, but beyond float32
        ({"player_number": 0}, "player number 0"),
        ({"player_number": 21}, "player number 21"),
        ({"team_number": 256}, "out of range"),
        ({"team_number": -1}, "out of range"),
    ],
)
def test_pack_return_never_sends_what_the_gamecontroller_rejects(changes: dict, pattern: str) -> None:
    with pytest.raises(ProtocolError, match=pattern):
        pack_return(dataclasses.replace(RETURN, **changes))


finite_f32 = st.floats(width=32, allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(
    number=st.integers(1, 20), team=u8s, fallen=st.integers(0, 1), values=st.lists(finite_f32, min_size=6, max_size=6)
)
def test_any_valid_return_packet_survives_unpack_and_pack(number: int, team: int, fallen: int, values: list) -> None:
    buf = bytearray(32)
    buf[0:4] = b"RGrt"
    for offset, value in zip((4, 5, 6, 7), (4, number, team, fallen)):
        put_u8(buf, offset, value)
    for offset, value in zip(FLOAT_OFFSETS, values):
        put_f32(buf, offset, value)
    assert pack_return(unpack_return(bytes(buf))) == bytes(buf)  # mm <-> m loses nothing at float32


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=140))
def test_fuzz_gamecontroller_decoders(data: bytes) -> None:
    for decoder in (unpack_control, unpack_return):
        try:
            decoder(data)
        except ProtocolError:
            pass


# --- team messages -------------------------------------------------------------------------

team_messages = st.builds(
    TeamMessage, team=u8s, number=st.integers(1, 20),
    **{name: st.floats(width=32) for name in ("x", "y", "theta", "confidence", "ball_x", "ball_y", "ball_age")},
    fallen=st.booleans(), role=st.text("abcdefghijklmnopqrstuvwxyz_", max_size=24),
)


def same_team_message(a: TeamMessage, b: TeamMessage) -> bool:
    return values_equal(dataclasses.astuple(a), dataclasses.astuple(b))  # NaN-aware


@settings(max_examples=300, deadline=None)
@given(team_messages)
def test_team_message_round_trip_within_128_bytes(msg: TeamMessage) -> None:
    data = pack_team_message(msg)
    assert len(data) <= MAX_SIZE
    assert same_team_message(unpack_team_message(data), msg)


def test_team_message_hand_built_bytes() -> None:
    """Our wire format: "CBtm", then a msgpack list of the fields in order, floats as msgpack float32."""

    def f32(value: float) -> bytes:
        return b"\xca" + np.array(value, dtype=">f4").tobytes()  # msgpack float32 is big-endian

    data = (
        b"CBtm" + bytes([0x9B, 5, 2]) + f32(1.5) + f32(-0.5) + f32(0.25) + f32(0.75) + f32(2.0) + f32(-1.0)
        + f32(3.5) + b"\xc3" + bytes([0xA8]) + b"attacker"
    )
    msg = TeamMessage(5, 2, 1.5, -0.5, 0.25, 0.75, 2.0, -1.0, 3.5, True, "attacker")
    assert pack_team_message(msg) == data
    assert unpack_team_message(data) == msg


def test_team_message_floats_travel_as_float32() -> None:
    got = unpack_team_message(pack_team_message(TeamMessage(1, 2, x=0.1)))
    assert got.x == float(np.float32(0.1)) and got.x != 0.1


def test_full_team_message_fits() -> None:
    worst = TeamMessage(254, 20, *(math.pi,) * 7, fallen=True, role="goalkeeper_substitute")
    assert len(pack_team_message(worst)) <= MAX_SIZE


def _body(*values: object) -> bytes:
    return b"CBtm" + msgpack.packb(list(values), use_single_float=True)


GOOD = (5, 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, False, "")


@pytest.mark.parametrize(
    "data, pattern",
    [
        (b"", "header is b''"),
        (b"CBtm", "not msgpack"),
        (b"RGme" + _body(*GOOD)[4:], "header is b'RGme'"),
        (b"CBtm\xc1", "not msgpack"),
        (_body(*GOOD) + b"\x00", "not msgpack"),
        (b"CBtm" + b"\x80", "must be a list of 11"),  # a map
        (_body(*GOOD[:-1]), "must be a list of 11"),
        (_body(*GOOD, "extra"), "'ball_confidence' is str"),  # the twelfth field is the auction's first
        (_body("5", *GOOD[1:]), "'team' is str, expected int"),
        (_body(True, *GOOD[1:]), "'team' is bool, expected int"),
        (_body(5, 2.0, *GOOD[2:]), "'number' is float, expected int"),
        (_body(*GOOD[:2], "0", *GOOD[3:]), "'x' is str, expected float"),
        (_body(*GOOD[:3], None, *GOOD[4:]), "'y' is NoneType"),
        (_body(*GOOD[:9], 1, ""), "'fallen' is int, expected bool"),
        (_body(*GOOD[:10], b"attacker"), "'role' is bytes, expected str"),
        (_body(*GOOD[:10], "x" * 120), "exceeds 128"),
    ],
)
def test_malformed_team_messages(data: bytes, pattern: str) -> None:
    with pytest.raises(ProtocolError, match=pattern):
        unpack_team_message(data)


@pytest.mark.parametrize(
    "msg, pattern",
    [
        (TeamMessage(1, 2, role="x" * 100), "exceeds 128"),
        (TeamMessage(1, 2, role="ü" * 45), "exceeds 128"),
        (TeamMessage(2**70, 2), "cannot be encoded"),
        (TeamMessage(1, 2, x=1e39), "cannot be encoded"),
        (TeamMessage(1, 2, role=object()), "cannot be encoded"),  # type: ignore[arg-type]
    ],
)
def test_pack_team_message_rejects(msg: TeamMessage, pattern: str) -> None:
    with pytest.raises(ProtocolError, match=pattern):
        pack_team_message(msg)


@settings(max_examples=300, deadline=None)
@given(msg=team_messages, data=st.binary(max_size=160), flips=st.lists(st.tuples(st.integers(0), u8s), max_size=4))
def test_fuzz_team_message_decoder(msg: TeamMessage, data: bytes, flips: list[tuple[int, int]]) -> None:
    mutated = bytearray(pack_team_message(msg))
    for pos, byte in flips:
        mutated[pos % len(mutated)] = byte
    for candidate in (data, b"CBtm" + data, bytes(mutated)):
        try:
            unpack_team_message(candidate)
        except ProtocolError:
            pass
