"""The new-goal challenge's referee (issue 17, report Sec. 7.2.3): goals through the frame, and collisions.

The attacked goal is the new goal (sim/world.py's frame: two posts and a crossbar on the goal line, nothing
behind). A goal is the ball crossing the goal line between the posts (|y| below half the goal's width, less the
ball's radius); the ball is then put back at the start spot. A ball out elsewhere is put back there too (not a
goal), and so is a ball left lying (station/match/still_ball.py). A collision is the attacker coming within
COLLISION of a static robot's body centre; one is counted when it begins, and it ends when they are RELEASED
apart again. The referee judges from the truth only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from protocol import field as pitch
from protocol.messages import WorldTruth
from station.match.still_ball import StillBall

COLLISION = 0.24  # m between body centres: the torsos (0.3 m long, 0.18 m wide) touch, about
RELEASED = 0.32  # m: a collision is over when they are this far apart again
OUT_MARGIN = 0.05  # m beyond a line: the ball is out


@dataclass
class NewGoalTally:
    """What the challenge's summary holds: goal times (s), collisions (time s, static robot), balls out."""

    goals: list[float] = field(default_factory=list)
    collisions: list[tuple[float, str]] = field(default_factory=list)
    outs: int = 0
    left_lying: int = 0  # balls put back after lying still (station/match/still_ball.py)


class NewGoalReferee:
    """Watches the world (`judge`); the attacker is `attacker` (colour, number), the goal at x = `goal_x` (m)."""

    def __init__(self, attacker: tuple[str, int], restart: tuple[float, float], goal_x: float) -> None:
        self.attacker, self.restart, self.goal_x = attacker, restart, goal_x
        self.tally = NewGoalTally()
        self._touching: set[str] = set()  # static robots the attacker is in contact with
        self._still = StillBall()
        self._before = 0.0  # m, the ball's distance along x towards the goal line at the frame before (signed)

    def judge(self, truth: WorldTruth) -> tuple[float, float] | None:
        """Judge one frame; where the ball must be put back (m, world frame), or None."""
        self._collisions(truth)
        x, y = truth.ball[0], truth.ball[1]
        sign = math.copysign(1.0, self.goal_x)
        crossed = self._before < abs(self.goal_x) <= x * sign  # this frame, over the line (not still beyond it)
        self._before = x * sign
        if crossed and abs(y) <= pitch.GOAL_WIDTH / 2 - pitch.BALL_RADIUS:
            self.tally.goals.append(truth.time)
            return self.restart
        if abs(x) > pitch.FIELD_LENGTH / 2 + OUT_MARGIN or abs(y) > pitch.FIELD_WIDTH / 2 + OUT_MARGIN:
            self.tally.outs += 1
            return self.restart
        if self._still.left_lying(truth.time, (x, y)):
            self.tally.left_lying += 1
            return self.restart
        return None

    def _collisions(self, truth: WorldTruth) -> None:
        me = next((r for r in truth.robots if (r.colour, r.number) == self.attacker), None)
        if me is None:
            return
        for r in truth.robots:
            if r is me:
                continue
            name = f"{r.colour} {r.number}"
            gap = math.hypot(r.pose.x - me.pose.x, r.pose.y - me.pose.y)
            if gap < COLLISION and name not in self._touching:
                self._touching.add(name)
                self.tally.collisions.append((truth.time, name))
            elif gap > RELEASED:
                self._touching.discard(name)

    def summary(self) -> dict[str, object]:
        """The goals and collisions so far, for the challenge's summary."""
        t = self.tally
        return {
            "goals": len(t.goals),
            "goal_times": [round(g, 2) for g in t.goals],
            "collisions": len(t.collisions),
            "each_collision": [{"time": round(c[0], 2), "robot": c[1]} for c in t.collisions],
            "balls_out": t.outs,
            "balls_left_lying": t.left_lying,
            "line": f"{len(t.goals)} goals, {len(t.collisions)} collisions",
        }
