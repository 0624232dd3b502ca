"""What the GameController's return packet says about localization: the estimated pose and the ball.

The pose is the localizer's, in our team's frame: +x towards the goal we attack, which is the frame
the GameController asks for (reference/GAMECONTROLLER.md); after half time the Core's localizer is
in the other team's frame already, so the report needs no turning of its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.localization.landmarks import BALL
from protocol.messages import Environment, PoseEstimate


@dataclass(frozen=True)
class LocalizationReport:
    """Pose (m, rad, our team's field frame), ball age (s since seen, -1 never or not now), ball relative to us (m)."""

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    ball_age: float = -1.0
    ball_x: float = 0.0
    ball_y: float = 0.0


def localization_report(estimate: PoseEstimate | None, environment: Environment | None) -> LocalizationReport:
    """The report from the latest estimate and My Environment's ball (non-finite values are left out)."""
    x = y = theta = 0.0
    if estimate is not None and all(math.isfinite(v) for v in (estimate.x, estimate.y, estimate.theta)):
        x, y, theta = estimate.x, estimate.y, estimate.theta
    ball = None
    if environment is not None:
        ball = next((o for o in environment.objects if o.kind == BALL), None)
    if ball is None or not (math.isfinite(ball.distance) and math.isfinite(ball.bearing)):
        return LocalizationReport(x, y, theta)
    return LocalizationReport(x, y, theta, max(0.0, ball.age), ball.distance * math.cos(ball.bearing),
                              ball.distance * math.sin(ball.bearing))
