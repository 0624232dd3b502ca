"""Where the officials put a robot by hand (RULES-2006.md), as poses (x, y, theta: m, m, rad) in the world's frame.

- Off the field (a penalty, and half time's first step): on the carpet's border beside the team's own half,
  each team on a side line of its own, a place per player number (`parking_place`).
- Back in (a penalty served): at the halfway line on the side away from the ball, facing into the field
  (`return_place`).
- At its kick-off place (half time, when the teams change ends and are carried to their new halves; and at
  SET, a robot not in a legal position, as the referee places it): the rules' kick-off set-up
  (protocol.field.kickoff_position) in the half the team defends now (`kickoff_place`, `illegal_at_kick_off`).

The world knows physics, not rules: the match runner sends these poses as its place_robot commands.
"""

from __future__ import annotations

import math

from protocol import field as pitch
from protocol.messages import Pose2D
from station.match.referee import defended_goal, own_goal_sign

SIDELINE_OFF = pitch.FIELD_WIDTH / 2 + 0.12  # m, |y| where a robot off the field waits: the carpet's border
PARKING_X = (0.25, 0.3)  # m, |x| of player 1's parking place in its own half, and the step between numbers
RETURN_INSET = 0.15  # m, a returning robot is put this far inside the side line, at the halfway line
RETURN_X = 0.2  # m, |x| of the returning robot: in its own half, just off the halfway line

Place = tuple[float, float, float]  # x, y, theta: m, m, rad, world frame


def parking_place(colour: str, number: int, first_half: bool) -> Place:
    """Where robot `colour` `number` waits off the field: on the carpet's border beside its own half (each team
    on a side line of its own, red at +y, blue at -y, between the beacons), facing +x."""
    side = 1.0 if colour == "red" else -1.0
    x = own_goal_sign(colour, first_half) * (PARKING_X[0] + PARKING_X[1] * (number - 1))
    return (x, side * SIDELINE_OFF, 0.0)


def return_place(colour: str, first_half: bool, ball_y: float) -> Place:
    """Where a robot whose penalty is served comes back: at the halfway line in its own half, just inside the
    side line away from the ball (the +y one, if the ball is on the centre line), facing into the field."""
    y = -math.copysign(pitch.FIELD_WIDTH / 2 - RETURN_INSET, ball_y if ball_y != 0 else 1.0)
    return (own_goal_sign(colour, first_half) * RETURN_X, y, -math.copysign(math.pi / 2, y))


def kickoff_place(colour: str, number: int, first_half: bool, kicking: str) -> Place:
    """Robot `colour` `number`'s kick-off place in the half its team defends now (`first_half`), `kicking`
    the colour that kicks off: the place its own READY walks it to (protocol.field.kickoff_position)."""
    x, y, theta = pitch.kickoff_position(number, kicking=colour == kicking)
    x, y, theta = pitch.team_frame(x, y, theta, defended_goal(colour, first_half))
    return (x, y, math.atan2(math.sin(theta), math.cos(theta)))


def illegal_at_kick_off(pose: Pose2D, colour: str, first_half: bool, kicking: str) -> str | None:
    """Why a robot at `pose` may not stand there for a kick-off (None if it may): its centre must be on the
    field in its own half, and a robot of the team not kicking off outside the centre circle."""
    if abs(pose.x) > pitch.FIELD_LENGTH / 2 or abs(pose.y) > pitch.FIELD_WIDTH / 2:
        return f"off the field at ({pose.x:.2f}, {pose.y:.2f})"
    if own_goal_sign(colour, first_half) * pose.x < 0.0:
        return f"in the opponents' half at ({pose.x:.2f}, {pose.y:.2f})"
    if colour != kicking and math.hypot(pose.x, pose.y) < pitch.CENTRE_CIRCLE_RADIUS:
        return f"in the centre circle at ({pose.x:.2f}, {pose.y:.2f}), the other team kicks off"
    return None
