"""The passing challenge's field (issue 17; RULES-2006.md, the nearest formal rule, SPL 2009): a middle band between
the two lines tangent to the centre circle (|x| < CENTRE_CIRCLE_RADIUS), robots on either side of it.

Shared by the passer role (which side a robot plays, where it waits) and the challenge's referee
(station/match/passing_referee.py: a pass crosses the band). Player numbers alternate sides: odd ones play on the
-x side, even ones on the +x side; each waits at its HOME spot (field frame of its team, m).
"""

from __future__ import annotations

from protocol import field

BAND = field.CENTRE_CIRCLE_RADIUS  # m, |x| of the band's edges: the lines tangent to the centre circle
#: m, field frame: where each player waits for a pass, by number (numbers beyond these: `home`)
HOME: dict[int, tuple[float, float]] = {1: (-0.85, 0.55), 2: (0.85, 0.0), 3: (-0.85, -0.55), 4: (0.85, 0.9)}
DEFAULT_HOME_X = 0.85  # m, |x| of the home of a number not in HOME


def side(number: int) -> float:
    """-1.0 for the -x side (odd numbers), +1.0 for the +x side (even ones)."""
    return 1.0 if number % 2 == 0 else -1.0


def home(number: int) -> tuple[float, float]:
    """Where player `number` waits (m, field frame)."""
    return HOME.get(number, (side(number) * DEFAULT_HOME_X, 0.0))


def side_of(x: float) -> float:
    """The side of a point at `x` (m): -1.0, +1.0, or 0.0 inside the band."""
    return 0.0 if abs(x) < BAND else (1.0 if x > 0 else -1.0)
