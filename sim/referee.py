"""Referee: a simulated referee who keeps the ball in play when no GameController runs (the demo).

Once per camera frame it looks at the simulator's ground truth (the ball's position only; it never
touches a robot) and decides, with rules of our own (SPECS.md gives the field, not the referee):

- Goal: the ball wholly over a goal line between the posts, inside the goal. The goal is counted
  for that goal's colour, and after GOAL_PAUSE (so a viewer sees it) the ball goes back to the
  centre spot, at rest.
- Out: the ball wholly over a side line, or over a goal line outside the goal, for OUT_DELAY (a ball
  that comes back in by itself plays on). It is put back at the throw-in point (`throw_in_point`):
  THROW_IN_INSET in from the side line of the side where it went out, at the x where it went out
  but no nearer than THROW_IN_INSET to a goal line; a ball out over a goal line goes to the end of
  that side's throw-in line, beside the penalty box, never in front of the goal. (The league moves
  a thrown-in ball towards the goal of the team that played it out; we do not track who touched it.)

The decisions (`Referee.decide`) are pure geometry on (time, x, y) and know no body: the SimBody that has a
referee asks for one each camera frame and places the ball itself. Each decision is logged at INFO on the
"sim.referee" logger, with the score.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

from protocol import field

log = logging.getLogger("sim.referee")

GOAL_PAUSE = 2.0  # s, from a goal until the ball is back on the centre spot
OUT_DELAY = 1.0  # s, the ball out this long is put back (shorter excursions are a moment)
THROW_IN_INSET = 0.40  # m, distance of a throw-in point from the side line and from the goal lines
CENTRE_SPOT = (0.0, 0.0)  # m, field frame

# The lines belong to the field: a ball is over a line once it is wholly beyond the line's outer edge.
_OVER = field.LINE_WIDTH / 2 + field.BALL_RADIUS  # m, from a line's centre to the centre of a ball wholly over it
_HALF_LENGTH = field.FIELD_LENGTH / 2  # m, |x| of the goal lines
_HALF_WIDTH = field.FIELD_WIDTH / 2  # m, |y| of the side lines
_THROW_IN_X = _HALF_LENGTH - THROW_IN_INSET  # m, largest |x| of a throw-in point
_THROW_IN_Y = _HALF_WIDTH - THROW_IN_INSET  # m, |y| of the throw-in lines

_NAMES = {field.YELLOW: "yellow", field.SKYBLUE: "sky-blue"}  # goal colours as a viewer reads them


def goal_at(x: float, y: float) -> str | None:
    """The colour of the goal the ball (centre at x, y m, field frame) is wholly inside, else None."""
    for colour, (gx, _) in field.GOAL_CENTRES.items():
        behind = math.copysign(1.0, gx) * x - _HALF_LENGTH  # m behind this goal's line (negative: in front)
        if _OVER < behind < field.GOAL_DEPTH and abs(y) < field.GOAL_WIDTH / 2:
            return colour
    return None


def is_out(x: float, y: float) -> bool:
    """True when the ball (centre at x, y m) is wholly over a side line or a goal line, and not in a goal."""
    return (abs(y) > _HALF_WIDTH + _OVER or abs(x) > _HALF_LENGTH + _OVER) and goal_at(x, y) is None


def throw_in_point(x: float, y: float) -> tuple[float, float]:
    """Where a ball that went out at (x, y) (m, field frame: its first position wholly out) is put back.

    Over a side line: THROW_IN_INSET in from that side line, at x, clamped to THROW_IN_INSET from the
    goal lines. Over a goal line outside the goal: the end of the throw-in line on the ball's side,
    THROW_IN_INSET from that goal line.
    """
    side = math.copysign(1.0, y)
    if abs(y) > _HALF_WIDTH + _OVER:  # over a side line (at a corner too: the clamp gives the same point)
        return max(-_THROW_IN_X, min(_THROW_IN_X, x)), side * _THROW_IN_Y
    return math.copysign(_THROW_IN_X, x), side * _THROW_IN_Y


@dataclass(frozen=True)
class Placement:
    """A referee's decision to put the ball at (x, y) (m, field frame), at rest, and why."""

    x: float
    y: float
    reason: str  # "goal" (back on the centre spot) or "out" (a throw-in)


class Referee:
    """Watches the ball once per camera frame; counts goals and puts the ball back in play (module docstring).

    `score[colour]` counts the goals scored in the goal of that colour.
    """

    def __init__(self, goal_pause: float = GOAL_PAUSE, out_delay: float = OUT_DELAY) -> None:
        if goal_pause < 0 or out_delay < 0:
            raise ValueError(f"Referee: goal_pause and out_delay must be >= 0 s, got {goal_pause}, {out_delay}")
        self.goal_pause = goal_pause  # s
        self.out_delay = out_delay  # s
        self.score: dict[str, int] = {colour: 0 for colour in field.GOALS}
        self._goal_time: float | None = None  # s, when the pending goal was scored
        self._out_since: float | None = None  # s, when the ball was first seen out
        self._out_at: tuple[float, float] = (0.0, 0.0)  # m, where it was first seen out

    def decide(self, time: float, x: float, y: float) -> Placement | None:
        """The decision for the ball at (x, y) (m, field frame) at `time` (s, increasing): where to put it, or None."""
        if self._goal_time is not None:  # a goal was scored: nothing else counts until the ball is back
            if time - self._goal_time < self.goal_pause:
                return None
            self._goal_time = None
            log.info("referee: ball on the centre spot; play on (%s)", self.score_text())
            return Placement(*CENTRE_SPOT, "goal")
        colour = goal_at(x, y)
        if colour is not None:
            self.score[colour] += 1
            self._goal_time, self._out_since = time, None
            log.info(
                "referee: goal in the %s goal (%s); the ball goes back to the centre spot in %.0f s",
                _NAMES[colour], self.score_text(), self.goal_pause,
            )
            return None
        if not is_out(x, y):
            self._out_since = None
            return None
        if self._out_since is None:
            self._out_since, self._out_at = time, (x, y)
        if time - self._out_since < self.out_delay:
            return None
        self._out_since = None
        px, py = throw_in_point(*self._out_at)
        log.info(
            "referee: ball out at (%.2f, %.2f) m; thrown in at (%.2f, %.2f) m (%s)",
            *self._out_at, px, py, self.score_text(),
        )
        return Placement(px, py, "out")

    def score_text(self) -> str:
        """The score, goals in each goal: "yellow goal 0 : sky-blue goal 1"."""
        return " : ".join(f"{_NAMES[c]} goal {self.score[c]}" for c in field.GOALS)
