"""Robot-to-robot team messages: at most 128 bytes, UDP broadcast to port 10000 + team.

Our format: the 4-byte header "CBtm", then a msgpack map of plain fields.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import msgpack

from protocol.errors import ProtocolError

HEADER = b"CBtm"
MAX_SIZE = 128  # bytes, league limit


@dataclass(frozen=True)
class TeamMessage:
    """What a player tells its team mates: who it is, where it thinks it is and the ball."""

    team: int
    number: int
    x: float = 0.0  # m, field frame
    y: float = 0.0  # m
    theta: float = 0.0  # rad
    confidence: float = 0.0  # [0, 1]
    ball_x: float = 0.0  # m, field frame
    ball_y: float = 0.0  # m
    ball_age: float = -1.0  # s, -1 if never seen
    fallen: bool = False
    role: str = ""


_FIELDS = {
    "team": int, "number": int, "x": float, "y": float, "theta": float, "confidence": float,
    "ball_x": float, "ball_y": float, "ball_age": float, "fallen": bool, "role": str,
}


def pack_team_message(m: TeamMessage) -> bytes:
    """Encode; ProtocolError if it exceeds 128 bytes or a value cannot be encoded."""
    d = asdict(m)
    try:
        data = HEADER + msgpack.packb([d[k] for k in _FIELDS], use_single_float=True)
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
    if not isinstance(values, list) or len(values) != len(_FIELDS):
        raise ProtocolError(f"team message body must be a list of {len(_FIELDS)} values")
    out = {}
    for (name, tp), v in zip(_FIELDS.items(), values):
        ok = isinstance(v, tp) and not (tp is not bool and isinstance(v, bool))
        if tp is float and isinstance(v, int) and not isinstance(v, bool):
            v, ok = float(v), True
        if not ok:
            raise ProtocolError(f"team message field {name!r} is {type(v).__name__}, expected {tp.__name__}")
        out[name] = v
    return TeamMessage(**out)
