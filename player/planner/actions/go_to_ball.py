"""Go to ball (Fig. 5.2): walk to a point behind the ball, on the line from the target goal through the ball.

From there the grab takes the ball at the chest already facing (roughly) the goal, so aligning with
the ball held is short. A robot on the goal's side of the ball walks round it, on its own side, first.
"""

from __future__ import annotations

import math

from player.planner.actions.action import Action, Cause, Step
from player.planner.basic_skills import BasicSkills
from player.planner.world_model import WorldModel
from protocol.angles import wrap

AROUND = 0.2  # m: the way round the ball passes this much wider than the approach distance
FACING = 0.5  # rad: heading error to the approach line accepted at the hand-over
CENTRED = 0.35  # rad: the ball this close to straight ahead at the hand-over


class GoToBall(Action):
    """Halts with SUCCESS near the ball and behind it, BALL_LOST, or TIMEOUT."""

    name = "go_to_ball"

    @property
    def time_limit(self) -> float:
        return self.params.go_to_ball_time_limit

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        ball = world.ball
        if ball is None:
            return Cause.BALL_LOST
        d = self.params.approach_distance
        ux, uy = approach_direction(world)  # unit vector from the goal through the ball (robot frame)
        heading = math.atan2(-uy, -ux)  # facing the goal through the ball
        head = skills.track_ball(ball)
        if ball.distance < self.params.approach_done and abs(ball.bearing) < CENTRED and abs(heading) < FACING:
            return Cause.SUCCESS
        behind = -(ball.x * ux + ball.y * uy)  # how far the robot (the origin) is behind the ball along u
        if behind < 0.5 * d:  # level with the ball or on the goal's side of it: go round
            px, py = -uy, ux
            side = 1.0 if -(ball.x * px + ball.y * py) >= 0 else -1.0
            wx = ball.x + 0.5 * d * ux + side * (d + AROUND) * px
            wy = ball.y + 0.5 * d * uy + side * (d + AROUND) * py
            return skills.walk_to(wx, wy, None, head)
        return skills.walk_to(ball.x + d * ux, ball.y + d * uy, wrap(heading), head)


def approach_direction(world: WorldModel) -> tuple[float, float]:
    """Unit vector (robot frame) from the target goal through the ball; without a goal, from the ball to the robot."""
    ball = world.ball
    assert ball is not None
    goal = world.target_goal
    if goal is None:
        gx, gy = ball.x + ball.x, ball.y + ball.y  # as if the goal lay straight beyond the ball
    else:
        gx, gy = goal
    dx, dy = ball.x - gx, ball.y - gy
    n = math.hypot(dx, dy)
    if n < 1e-6:
        return -1.0, 0.0
    return dx / n, dy / n
