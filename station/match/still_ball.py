"""A ball left lying (the challenges' officials, issue 17): the ball has not moved by more than STILL_RADIUS for
STILL_TIME s of simulated time. A challenge has no opponent to free it, and a robot pushing a static one, or a ball
behind a robot's back that nobody sees, would otherwise end the run; the referee puts it back in play (as the
match's referee calls a game stuck)."""

from __future__ import annotations

import math
from dataclasses import dataclass

STILL_RADIUS = 0.05  # m: moving less than this, the ball lies still
STILL_TIME = 20.0  # s: lying still this long, it is put back in play


@dataclass
class StillBall:
    """Feed it the ball each frame (`left_lying`); True once it has lain still STILL_TIME s (then it starts over)."""

    since: float | None = None  # s, when the ball came to lie where it lies
    where: tuple[float, float] = (0.0, 0.0)  # m

    def left_lying(self, time: float, ball: tuple[float, float]) -> bool:
        if self.since is None or math.dist(ball, self.where) > STILL_RADIUS:
            self.since, self.where = time, ball
            return False
        if time - self.since >= STILL_TIME:
            self.since = None
            return True
        return False
