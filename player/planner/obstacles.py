"""Robots in the way (issue 15): steer a walk round a seen robot, and tell when a mate is at the ball.

The method is a side-step point, not a potential field: when the straight path from the robot to its walk target
passes a seen robot's centre nearer than the clearance, the walk goes first to a point beside that robot, the
clearance out from its centre on the side away from the path. It has one parameter with a plain meaning (how wide
to pass), no gain to tune against the walk's own, and no local minimum in which two terms cancel; each frame the
point is worked out afresh, so it slides along as the robot passes and vanishes once the path is clear (it lies a
little beyond the robot in the way, so that the walk there runs forward past it, never sideways beside it). Only the
nearest robot in the way is steered round (a second one is handled when the first is behind).

A target within half the clearance of a robot (the ball at an opponent's feet) is walked to straight: there is no way
round to it, and the pushing guard (pushing.py) limits the contact. All in the robot frame (m, x forward, y left).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from player.planner.world_model import Ball, SeenRobot

AHEAD = 0.5  # clearances: the side-step point lies this far beyond the robot in the way, along the path
AT_TARGET = 0.5  # clearances: a robot this near the target stands at it (no way round to it)


def steer_around(x: float, y: float, robots: Sequence[SeenRobot], clearance: float, near: float) -> tuple[float, float]:
    """The point to walk to now on the way to the robot-frame target (x, y): the target itself when no robot of
    `robots` (nearest first) lies in the way, else a side-step point `clearance` m beside the nearest in the way.
    A target nearer than `near` m is walked to straight."""
    distance = math.hypot(x, y)
    if distance < max(near, 1e-6):
        return x, y
    ux, uy = x / distance, y / distance  # along the path
    for robot in robots:
        along = robot.x * ux + robot.y * uy
        across = uy * robot.x - ux * robot.y  # > 0: the robot lies right of the path
        if along <= 0.0 or along >= distance or abs(across) >= clearance:
            continue  # behind us, beyond the target, or wide of the path
        if math.hypot(x - robot.x, y - robot.y) < AT_TARGET * clearance:
            return x, y  # the target is at the robot: no way round to it
        side = 1.0 if across > 0 else -1.0  # pass on the side away from it: left of the path if it lies right
        ahead = AHEAD * clearance  # a little beyond it, so that the way there runs forward, past it
        return robot.x - side * uy * clearance + ux * ahead, robot.y + side * ux * clearance + uy * ahead
    return x, y


def mate_at_ball(ball: Ball | None, robots: Sequence[SeenRobot], radius: float) -> SeenRobot | None:
    """A seen team mate within `radius` m of `ball` and nearer to it than we are (it holds or plays it), if any."""
    if ball is None:
        return None
    for robot in robots:
        at_ball = math.hypot(robot.x - ball.x, robot.y - ball.y)
        if robot.mate and at_ball <= radius and at_ball < ball.distance:
            return robot
    return None
