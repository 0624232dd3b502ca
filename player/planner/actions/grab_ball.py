"""Grab ball (Fig. 5.2): close in slowly, keeping the ball centred, until it is at the chest.

The camera cannot see a ball under the chin, so a ball last seen just in front of the chest that then
vanishes from view counts as grabbed.
"""

from __future__ import annotations

from player.planner.actions.action import Action, Cause, Step
from player.planner.basic_skills import BasicSkills
from player.planner.world_model import WorldModel

UNDER_CHIN = 0.08  # m: a ball last seen within grab_distance + this, centred, and gone from view is grabbed
STRAYED = 0.3  # m: the ball this much farther than where the grab may start has rolled away


class GrabBall(Action):
    """Halts with SUCCESS (ball at the chest), BALL_LOST, FAILED (it rolled away) or TIMEOUT."""

    name = "grab_ball"

    @property
    def time_limit(self) -> float:
        return self.params.grab_time_limit

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        p = self.params
        ball = world.ball
        if ball is None:
            return Cause.BALL_LOST
        centred = abs(ball.y) <= p.grab_width
        if ball.x <= p.grab_distance and centred:
            return Cause.SUCCESS
        if not ball.fresh and ball.x <= p.grab_distance + UNDER_CHIN and centred:
            return Cause.SUCCESS  # vanished under the chin
        if ball.distance > p.approach_done + STRAYED:
            return Cause.FAILED
        return skills.grab(ball, skills.track_ball(ball))
