"""Robot-to-robot team messages: at most 128 bytes, UDP broadcast to port 10000 + team.

Our format: the 4-byte header "CBtm", then a msgpack list of the fields in their order (floats as float32).
The first eleven fields are the original message's; the auction's fields came later, then the pass intent
(issue 17: whom the ball is about to be passed to and where it should arrive, so that the mate walks to meet
it). Fields after the eleventh that hold their defaults are left off the end of the list, and a list of 11 up
to all the fields decodes, the missing ones taking their defaults (an original message still decodes). At its
worst (every field at its longest) a message is 88 bytes (tests/test_team_message.py).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import msgpack

from protocol.errors import ProtocolError

HEADER = b"CBtm"
MAX_SIZE = 128  # bytes, league limit
NO_BID = -1.0  # m: the cost fields of a player that makes no bid
NEVER_SEEN = -1.0  # s: the ball age of a ball never seen
NO_PASS = 0  # pass_to of a player passing to nobody (player numbers start at 1)


@dataclass(frozen=True)
class TeamMessage:
    """What a player tells its team mates: who it is, where it thinks it is and the ball, its role and bids."""

    team: int
    number: int
    x: float = 0.0  # m, field frame
    y: float = 0.0  # m
    theta: float = 0.0  # rad
    confidence: float = 0.0  # [0, 1]
    ball_x: float = 0.0  # m, field frame
    ball_y: float = 0.0  # m
    ball_age: float = NEVER_SEEN  # s, -1 if never seen
    fallen: bool = False
    role: str = ""  # the role it plays
    ball_confidence: float = 0.0  # [0, 1], My Environment's
    attack_cost: float = NO_BID  # m, the auction's bid for attacker (player/planner/roles/auction.py)
    defend_cost: float = NO_BID  # m, ... for defender
    support_cost: float = NO_BID  # m, ... for supporter
    penalised: bool = False  # off the field: no bid, no ball
    pass_to: int = NO_PASS  # the mate's player number a pass of ours is on its way to (NO_PASS: none)
    pass_x: float = 0.0  # m, field frame: where the pass should arrive (with pass_to)
    pass_y: float = 0.0  # m


_TYPES: dict[str, type] = {
    "team": int,
    "number": int,
    "x": float,
    "y": float,
    "theta": float,
    "confidence": float,
    "ball_x": float,
    "ball_y": float,
    "ball_age": float,
    "fallen": bool,
    "role": str,
    "ball_confidence": float,
    "attack_cost": float,
    "defend_cost": float,
    "support_cost": float,
    "penalised": bool,
    "pass_to": int,
    "pass_x": float,
    "pass_y": float,
}
OLD_FIELDS = 11  # the original message's fields, always sent
_DEFAULTS = astuple(TeamMessage(0, 0))


def pack_team_message(m: TeamMessage) -> bytes:
    """Encode; ProtocolError if it exceeds 128 bytes or a value cannot be encoded."""
    values = list(astuple(m))
    while len(values) > OLD_FIELDS and values[-1] == _DEFAULTS[len(values) - 1]:
        values.pop()  # a default at the end need not travel
    try:
        data = HEADER + msgpack.packb(values, use_single_float=True)
    except (OverflowError, TypeError, ValueError) as exc:  # an int beyond 64 bits, a float beyond float32, ...
        raise ProtocolError(f"team message cannot be encoded: {exc}") from None
    if len(data) > MAX_SIZE:
        raise ProtocolError(f"team message of {len(data)} bytes exceeds {MAX_SIZE}")
    return data


def unpack_team_message(data: bytes) -> TeamMessage:
    """Decode a team message; ProtocolError naming the fault."""
    if len(data) > MAX_SIZE:
        raise ProtocolError(f"team message of {len(data)} bytes exceeds {MAX_SIZE}")
    if data[:4] != HEADER:
        raise ProtocolError(f"team message header is {data[:4]!r}, expected {HEADER!r}")
    try:
        values = msgpack.unpackb(data[4:], raw=False)
    except Exception as exc:
        raise ProtocolError(f"team message body is not msgpack: {exc}") from None
    if not isinstance(values, list) or not OLD_FIELDS <= len(values) <= len(_TYPES):
        raise ProtocolError(f"team message body must be a list of {OLD_FIELDS} to {len(_TYPES)} values")
    out = {}
    for (name, tp), v in zip(_TYPES.items(), values):
        ok = isinstance(v, tp) and not (tp is not bool and isinstance(v, bool))
        if tp is float and isinstance(v, int) and not isinstance(v, bool):
            v, ok = float(v), True
        if not ok:
            raise ProtocolError(f"team message field {name!r} is {type(v).__name__}, expected {tp.__name__}")
        out[name] = v
    return TeamMessage(**out)
