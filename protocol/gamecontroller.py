"""SPL GameController packets: control packets v18 ("RGme", 118 bytes) and return
packets v4 ("RGrt", 32 bytes), byte-compatible with reference/GAMECONTROLLER.md.

All integers little-endian, packed without padding. Return packets carry
millimetres (converted here from our metres).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from protocol.errors import ProtocolError

CONTROL_HEADER = b"RGme"
CONTROL_VERSION = 18
RETURN_HEADER = b"RGrt"
RETURN_VERSION = 4
CONTROL_PORT = 3838
RETURN_PORT = 3939
TEAM_PORT_BASE = 10000  # team messages go to 10000 + team number
MAX_PLAYERS = 20

_CONTROL_HEAD = struct.Struct("<4s10B2h")  # 18 bytes
_TEAM_INFO = struct.Struct("<6B2H" + "2B" * MAX_PLAYERS)  # 50 bytes
_RETURN = struct.Struct("<4s4B3ff2f")  # 32 bytes
CONTROL_SIZE = _CONTROL_HEAD.size + 2 * _TEAM_INFO.size  # 118
RETURN_SIZE = _RETURN.size  # 32

STATES = ("INITIAL", "READY", "SET", "PLAYING", "FINISHED", "STANDBY")
SET_PLAYS = ("NONE", "GOAL_KICK", "PUSHING_FREE_KICK", "CORNER_KICK", "KICK_IN", "PENALTY_KICK")
GAME_PHASES = ("NORMAL", "PENALTY_SHOOT_OUT", "OVERTIME", "TIMEOUT")
COLOURS = ("BLUE", "RED", "YELLOW", "BLACK", "WHITE", "GREEN", "ORANGE", "PURPLE", "BROWN", "GRAY")
PENALTIES = {
    0: "NONE",
    1: "ILLEGAL_BALL_CONTACT",
    2: "PUSHING",
    3: "ILLEGAL_MOTION_IN_SET",
    4: "INACTIVE",
    5: "ILLEGAL_POSITION",
    6: "LEAVING_THE_FIELD",
    7: "REQUEST_FOR_PICKUP",
    8: "LOCAL_GAME_STUCK",
    9: "ILLEGAL_POSITION_IN_SET",
    10: "PLAYER_STANCE",
    11: "ILLEGAL_MOTION_IN_STANDBY",
    14: "SUBSTITUTE",
    15: "MANUAL",
}
NO_TEAM = 255


@dataclass(frozen=True)
class RobotInfo:
    """One player's penalty state."""

    penalty: int = 0
    secs_till_unpenalised: int = 0


@dataclass(frozen=True)
class TeamInfo:
    """One team in a control packet."""

    team_number: int = 0
    field_player_colour: int = 0
    goalkeeper_colour: int = 0
    goalkeeper: int = 1
    score: int = 0
    penalty_shot: int = 0
    single_shots: int = 0
    message_budget: int = 0
    players: tuple[RobotInfo, ...] = tuple(RobotInfo() for _ in range(MAX_PLAYERS))


@dataclass(frozen=True)
class ControlPacket:
    """GameController -> robots, struct version 18."""

    packet_number: int = 0
    players_per_team: int = 5
    competition_phase: int = 0
    competition_type: int = 0
    game_phase: int = 0
    state: int = 0
    set_play: int = 0
    first_half: int = 1
    kicking_team: int = NO_TEAM
    secs_remaining: int = 600
    secondary_time: int = 0
    teams: tuple[TeamInfo, TeamInfo] = (TeamInfo(), TeamInfo())

    @property
    def state_name(self) -> str:
        return STATES[self.state] if self.state < len(STATES) else f"UNKNOWN({self.state})"

    def team(self, number: int) -> TeamInfo | None:
        """The TeamInfo of team `number`, or None if it does not play."""
        for team in self.teams:
            if team.team_number == number:
                return team
        return None


def pack_control(p: ControlPacket) -> bytes:
    """Bytes of a control packet (e.g. for tests and a stand-in GameController)."""
    if len(p.teams) != 2:  # the layout has exactly two TeamInfo blocks
        raise ProtocolError(f"a control packet holds 2 teams, got {len(p.teams)}")
    try:
        head = _CONTROL_HEAD.pack(
            CONTROL_HEADER, CONTROL_VERSION, p.packet_number, p.players_per_team, p.competition_phase,
            p.competition_type, p.game_phase, p.state, p.set_play, p.first_half, p.kicking_team,
            p.secs_remaining, p.secondary_time,
        )
        teams = b""
        for t in p.teams:
            if len(t.players) != MAX_PLAYERS:
                raise ProtocolError(f"team {t.team_number}: expected {MAX_PLAYERS} players, got {len(t.players)}")
            flat = [v for r in t.players for v in (r.penalty, r.secs_till_unpenalised)]
            teams += _TEAM_INFO.pack(
                t.team_number, t.field_player_colour, t.goalkeeper_colour, t.goalkeeper, t.score,
                t.penalty_shot, t.single_shots, t.message_budget, *flat,
            )
    except struct.error as exc:
        raise ProtocolError(f"control packet field out of range: {exc}") from None
    return head + teams


def unpack_control(data: bytes) -> ControlPacket:
    """Decode a control packet; ProtocolError for a wrong length, header or version."""
    if len(data) != CONTROL_SIZE:
        raise ProtocolError(f"control packet has {len(data)} bytes, expected {CONTROL_SIZE}")
    head = _CONTROL_HEAD.unpack_from(data, 0)
    if head[0] != CONTROL_HEADER:
        raise ProtocolError(f"control packet header is {head[0]!r}, expected {CONTROL_HEADER!r}")
    if head[1] != CONTROL_VERSION:
        raise ProtocolError(f"control packet version is {head[1]}, expected {CONTROL_VERSION}")
    teams = []
    for i in range(2):
        v = _TEAM_INFO.unpack_from(data, _CONTROL_HEAD.size + i * _TEAM_INFO.size)
        players = tuple(RobotInfo(v[8 + 2 * k], v[9 + 2 * k]) for k in range(MAX_PLAYERS))
        teams.append(TeamInfo(*v[:8], players=players))
    return ControlPacket(*head[2:], teams=(teams[0], teams[1]))


@dataclass(frozen=True)
class ReturnPacket:
    """Robot -> GameController, struct version 4. Pose in metres here, millimetres on the wire."""

    player_number: int
    team_number: int
    fallen: bool = False
    x: float = 0.0  # m, field frame
    y: float = 0.0  # m
    theta: float = 0.0  # rad
    ball_age: float = -1.0  # s since the ball was seen, -1 if never
    ball_x: float = 0.0  # m, robot frame, forward
    ball_y: float = 0.0  # m, robot frame, left


def pack_return(p: ReturnPacket) -> bytes:
    """Bytes of a return packet; ProtocolError for values the GameController rejects."""
    if not 1 <= p.player_number <= MAX_PLAYERS:
        raise ProtocolError(f"player number {p.player_number} outside 1..{MAX_PLAYERS}")
    floats = (p.x * 1000, p.y * 1000, p.theta, p.ball_age, p.ball_x * 1000, p.ball_y * 1000)
    if not all(math.isfinite(v) for v in floats):
        raise ProtocolError(f"return packet holds a non-finite value: {floats}")
    try:
        return _RETURN.pack(RETURN_HEADER, RETURN_VERSION, p.player_number, p.team_number, int(bool(p.fallen)), *floats)
    except (struct.error, OverflowError) as exc:  # OverflowError: finite, but beyond float32
        raise ProtocolError(f"return packet field out of range: {exc}") from None


def unpack_return(data: bytes) -> ReturnPacket:
    """Decode a return packet, with the GameController's own checks."""
    if len(data) != RETURN_SIZE:
        raise ProtocolError(f"return packet has {len(data)} bytes, expected {RETURN_SIZE}")
    header, version, number, team, fallen, x, y, theta, age, bx, by = _RETURN.unpack(data)
    if header != RETURN_HEADER or version != RETURN_VERSION:
        raise ProtocolError(f"return packet header/version {header!r}/{version} is wrong")
    if not 1 <= number <= MAX_PLAYERS or fallen > 1:
        raise ProtocolError(f"return packet player {number} or fallen {fallen} is invalid")
    if not all(math.isfinite(v) for v in (x, y, theta, age, bx, by)):
        raise ProtocolError("return packet holds NaN")
    return ReturnPacket(number, team, bool(fallen), x / 1000, y / 1000, theta, age, bx / 1000, by / 1000)
