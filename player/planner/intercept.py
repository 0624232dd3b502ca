"""The intercept (issue 17): where a robot meets a rolling ball, from My Environment's ball and its velocity.

The ball rolls on the carpet slowing down by a constant deceleration (rolling friction) plus a drag proportional
to its speed (Bullet's damping, as sim/world.py sets them): dv/dt = -ROLL_DECELERATION - ROLL_DAMPING v. Solved,
a ball rolled at v0 travels s(t) = (v0 + a/k)(1 - exp(-k t)) / k - a t / k until it stops at
t_stop = ln(1 + k v0 / a) / k. The robot (at the origin of its own frame) walks omnidirectionally at
`walk_speed`; the intercept is the earliest point of the ball's path that the robot reaches no later than the
ball, or, if it reaches none in time, where the ball comes to rest. Everything is in the robot frame and comes
from the robot's own estimates; no ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ROLL_DECELERATION = 0.27  # m/s^2, the constant part of the ball's slowing (a ball at 1 m/s stops after ~1.5 m)
ROLL_DAMPING = 0.1  # 1/s, the part proportional to its speed
STEP = 0.05  # s, the time step along the ball's path
STILL = 0.05  # m/s: a ball slower than this is taken as lying still


def roll_time(speed: float) -> float:
    """s until a ball rolled at `speed` (m/s) stops."""
    a, k = ROLL_DECELERATION, ROLL_DAMPING
    return math.log1p(k * max(0.0, speed) / a) / k


def rolled(speed: float, t: float) -> float:
    """m a ball rolled at `speed` (m/s) has travelled after `t` s (it stops at roll_time)."""
    a, k = ROLL_DECELERATION, ROLL_DAMPING
    t = min(max(0.0, t), roll_time(speed))
    return (speed + a / k) * (1.0 - math.exp(-k * t)) / k - a * t / k


def launch_speed(distance: float) -> float:
    """m/s a ball must be rolled at to stop after `distance` m (bisection on `rolled`)."""
    low, high = 0.0, 10.0
    for _ in range(40):
        mid = 0.5 * (low + high)
        if rolled(mid, roll_time(mid)) < distance:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)


@dataclass(frozen=True)
class Intercept:
    """Where to meet the ball (m, robot frame), in how long the ball gets there (s), and whether the robot, walking
    at the speed given, gets there first (False: the point is where the ball will lie still)."""

    x: float
    y: float
    time: float
    in_time: bool

    @property
    def distance(self) -> float:
        return math.hypot(self.x, self.y)


def intercept(
    ball: tuple[float, float], velocity: tuple[float, float], walk_speed: float, reach: float = 0.0
) -> Intercept:
    """The intercept of a ball at `ball` (m) rolling at `velocity` (m/s), both in the robot frame, for a robot walking
    at `walk_speed` (m/s) that stops a ball within `reach` m of its body centre."""
    speed = math.hypot(*velocity)
    if speed < STILL:
        return Intercept(ball[0], ball[1], 0.0, True)
    ux, uy = velocity[0] / speed, velocity[1] / speed
    stop = roll_time(speed)
    t = 0.0
    while t <= stop:
        s = rolled(speed, t)
        x, y = ball[0] + s * ux, ball[1] + s * uy
        if max(0.0, math.hypot(x, y) - reach) <= walk_speed * t:
            return Intercept(x, y, t, True)
        t += STEP
    s = rolled(speed, stop)
    return Intercept(ball[0] + s * ux, ball[1] + s * uy, stop, False)


@dataclass
class RollTracker:
    """The ball's velocity from its recent sightings: a straight-line fit of the last `window` s of positions in the
    field frame (the robot may walk meanwhile), which smooths My Environment's frame-to-frame velocity. Sightings
    without a field position (no pose) fall back to My Environment's own velocity."""

    window: float = 0.6  # s of sightings fitted
    _seen: list[tuple[float, float, float]] | None = None  # (time s, x m, y m), field frame, oldest first

    def reset(self) -> None:
        self._seen = None

    def update(self, time: float, position: tuple[float, float] | None) -> None:
        """Note a sighting at `time` (s) at `position` (m, field frame; None: not seen now)."""
        if position is None:
            return
        seen = self._seen if self._seen is not None else []
        seen.append((time, position[0], position[1]))
        self._seen = [s for s in seen if time - s[0] <= self.window]

    def velocity(self) -> tuple[float, float] | None:
        """m/s, field frame: the fitted velocity (None: fewer than three sightings in the window)."""
        seen = self._seen
        if seen is None or len(seen) < 3:
            return None
        n = len(seen)
        mt = sum(s[0] for s in seen) / n
        var = sum((s[0] - mt) ** 2 for s in seen)
        if var <= 0.0:
            return None
        vx = sum((s[0] - mt) * s[1] for s in seen) / var
        vy = sum((s[0] - mt) * s[2] for s in seen) / var
        return vx, vy
