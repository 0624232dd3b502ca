"""Where the officials put a robot by hand, as poses (x, y, theta: m, m, rad) in the world's frame.

- Off the field (a penalty, a robot out for good, one carried with no free spot): on the carpet's border beside the
  team's own half, each team on a side line of its own, a place per player number (`parking_place`;
  RULES-2006.md: a penalised robot is taken off the field).
- Back in (a penalty served): at the halfway line on the side away from the ball, facing into the field
  (`return_place`; RULES-2006.md).
- At half time, when the teams change ends and are carried to their new halves: the kick-off set-up
  (protocol.field.kickoff_position) in the half the team defends now (`kickoff_place`).
- At SET, a robot not in a legal position (the referee's judgement: referee.illegal_at_kick_off), placed by
  hand (`hand_placement`).
  This is a later rule, not in the 2006 text (RULES-2006.md has no placement at SET): the SPL's manual
  placement. By that rule's spirit a robot placed by hand gets no better spot than it earned: every robot placed
  by hand, of either team, goes to its team's defending kick-off place (kickoff_position(number, kicking=False):
  the goalie in its goal, player 2 at 1 m from the halfway line on the centre line, players 3 and 4 at 1.2 m
  from it, 0.8 m to each side), all outside the centre circle in its own half, never the kicker's spot behind
  the ball.
- Any spot on the field is first checked against the robots already there (`clear_place`): a spot within
  CLEARANCE of another robot is taken, and the robot goes to the first free spot shifted towards its own goal.

The world knows physics, not rules: the match runner sends these poses as its place_robot commands.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from protocol import field as pitch
from station.match.game_controller import COLOURS, check_colour
from station.match.referee import defended_goal, own_goal_sign

SIDELINE_OFF = pitch.FIELD_WIDTH / 2 + 0.12  # m, |y| where a robot off the field waits: the carpet's border
PARKING_X = (0.25, 0.3)  # m, |x| of player 1's parking place in its own half, and the step between numbers
RETURN_INSET = 0.15  # m, a returning robot is put this far inside the side line, at the halfway line
RETURN_X = 0.2  # m, |x| of the returning robot: in its own half, just off the halfway line
CLEARANCE = 0.3  # m, centre to centre: no robot is set down nearer another than this
FIELD_INSET = 0.15  # m, a fallback spot stays this far inside the field's lines
FALLBACK_STEPS = 8  # shifts of CLEARANCE towards the own goal tried, each also a CLEARANCE to either side

Place = tuple[float, float, float]  # x, y, theta: m, m, rad, world frame


def parking_place(colour: str, number: int, first_half: bool) -> Place:
    """Where robot `colour` `number` waits off the field: on the carpet's border beside its own half (each team
    on a side line of its own, red at +y, blue at -y, between the beacons), facing +x."""
    check_colour(colour, "placement")
    side = 1.0 if colour == "red" else -1.0
    x = own_goal_sign(colour, first_half) * (PARKING_X[0] + PARKING_X[1] * (number - 1))
    return (x, side * SIDELINE_OFF, 0.0)


def return_place(colour: str, first_half: bool, ball_y: float) -> Place:
    """Where a robot whose penalty is served comes back: at the halfway line in its own half, just inside the
    side line away from the ball (the +y one, if the ball is on the centre line), facing into the field."""
    check_colour(colour, "placement")
    y = -math.copysign(pitch.FIELD_WIDTH / 2 - RETURN_INSET, ball_y if ball_y != 0 else 1.0)
    return (own_goal_sign(colour, first_half) * RETURN_X, y, -math.copysign(math.pi / 2, y))


def kickoff_place(colour: str, number: int, first_half: bool, kicking: str) -> Place:
    """Robot `colour` `number`'s kick-off place in the half its team defends now (`first_half`), `kicking`
    the colour that kicks off: the place its own READY walks it to (protocol.field.kickoff_position)."""
    check_colour(colour, "placement")
    check_colour(kicking, "placement")
    x, y, theta = pitch.kickoff_position(number, kicking=colour == kicking)
    x, y, theta = pitch.team_frame(x, y, theta, defended_goal(colour, first_half))
    return (x, y, math.atan2(math.sin(theta), math.cos(theta)))


def hand_placement(colour: str, number: int, first_half: bool) -> Place:
    """Where the referee places robot `colour` `number` by hand at SET (a later rule, not in the 2006 text: see
    the module's docstring): its team's defending kick-off place, outside the centre circle in its own half,
    whichever team kicks off."""
    check_colour(colour, "placement")
    return kickoff_place(colour, number, first_half, kicking=COLOURS[1 - COLOURS.index(colour)])


def clear_place(place: Place, colour: str, first_half: bool, others: Iterable[tuple[float, float]]) -> Place | None:
    """`place` if no robot at `others` (x, y: m) stands within CLEARANCE of it; else the first free spot shifted
    from it towards `colour`'s own goal in CLEARANCE steps (straight on, then a CLEARANCE to either side), kept
    FIELD_INSET inside the field; None if none of those is free."""
    check_colour(colour, "placement")
    taken = list(others)
    x, y, theta = place
    sign = own_goal_sign(colour, first_half)
    x_max, y_max = pitch.FIELD_LENGTH / 2 - FIELD_INSET, pitch.FIELD_WIDTH / 2 - FIELD_INSET
    candidates = [(x, y)]
    for step in range(1, FALLBACK_STEPS + 1):
        shifted = max(-x_max, min(x_max, x + sign * step * CLEARANCE))
        candidates += [(shifted, max(-y_max, min(y_max, y + side * CLEARANCE))) for side in (0, 1, -1)]
    for spot in candidates:
        if all(math.dist(spot, other) >= CLEARANCE for other in taken):
            return (spot[0], spot[1], theta)
    return None
