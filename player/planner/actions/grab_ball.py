"""Grab ball (Fig. 5.2): close in slowly, keeping the ball centred, until it is at the chest.

The camera cannot see a ball under the chin, so a ball last seen just in front of the chest that then
vanishes from view counts as grabbed. A mate seen at the ball, or (for a field player) the ball in our penalty
area, fails the grab: the role goes back to the ball, which keeps off it (go_to_ball.py).
"""

from __future__ import annotations

from player.planner.actions.action import Cause, HoldingAction, Step, at_chin
from player.planner.basic_skills import BasicSkills
from player.planner.obstacles import mate_at_ball
from player.planner.world_model import WorldModel

UNDER_CHIN = 0.08  # m: a ball last seen within grab_distance + this, centred, and gone from view is grabbed
STRAYED = 0.3  # m: the ball this much farther than where the grab may start has rolled away


class GrabBall(HoldingAction):
    """Halts with SUCCESS (ball at the chest), BALL_LOST, FAILED (it rolled away), HOLD_LIMIT (the ball at the
    chin too long without the grab succeeding) or TIMEOUT."""

    name = "grab_ball"
    holds_from_start = False  # the hold begins when the ball reaches the chin

    @property
    def time_limit(self) -> float:
        return self.params.grab_time_limit

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        p = self.params
        ball = world.ball
        if ball is None:
            return Cause.BALL_LOST
        if ball.fresh and at_chin(ball.x, ball.y):
            self.begin_hold(world)
        centred = abs(ball.y) <= p.grab_width
        if ball.x <= p.grab_distance and centred:
            return Cause.SUCCESS
        if not ball.fresh and ball.x <= p.grab_distance + UNDER_CHIN and centred:
            return Cause.SUCCESS  # vanished under the chin
        if ball.distance > p.approach_done + STRAYED:
            return Cause.FAILED
        if mate_at_ball(ball, skills.obstacles(world), p.mate_ball_radius) is not None or skills.ball_in_own_area(
            world
        ):
            return Cause.FAILED
        return skills.grab(ball, skills.track_ball(ball))
