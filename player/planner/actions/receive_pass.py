"""Receive a pass (issue 17): walk to meet the ball a mate has kicked (or said it will), face it, stop it.

Before the ball rolls, the receiver walks to the point the passer told (its team message's pass_x, pass_y) and
faces the ball. Once the ball rolls (its fitted speed above ROLLING), the receiver walks to the intercept
(player/planner/intercept.py: the earliest point of the ball's path it reaches in time), facing the ball, so that
the ball runs into its front legs and chest and stops there. Halts with SUCCESS when the ball lies (or has come)
near and slow: the role then takes it on (grab); BALL_LOST without a ball; TIMEOUT after RECEIVE_TIME.
"""

from __future__ import annotations

import math

from player.planner.actions.action import Action, Cause, Step
from player.planner.basic_skills import BasicSkills
from player.planner.intercept import RollTracker, intercept
from player.planner.world_model import WorldModel

RECEIVE_TIME = 12.0  # s at most: a pass that never comes
ROLLING = 0.25  # m/s: the ball faster than this is on its way
RECEIVER_SPEED = 0.2  # m/s, the walk counted on in the intercept
REACH = 0.12  # m: the ball this near the body centre's path is stopped by the legs
STOPPED = 0.6  # m: the ball slow within this distance is ours to take on


class ReceivePass(Action):
    """Meets the ball; `told` is where the passer said the ball will arrive (m, field frame; None: not told)."""

    name = "receive_pass"

    @property
    def time_limit(self) -> float:
        return RECEIVE_TIME

    def reset(self) -> None:
        super().reset()
        self.tracker = RollTracker()
        self.told: tuple[float, float] | None = None

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        ball = world.ball
        if ball is None:
            return Cause.BALL_LOST
        if ball.seen_now:
            self.tracker.update(world.time, ball.field_position)
        head = skills.track_ball(ball)
        velocity = self.tracker.velocity()
        speed = math.hypot(*velocity) if velocity is not None else 0.0
        if speed < ROLLING:
            if ball.distance < STOPPED:
                return Cause.SUCCESS
            here = world.to_robot(*self.told) if self.told is not None else None
            if here is None:
                return skills.turn_to(ball.bearing, head)
            return skills.walk_to(here[0], here[1], ball.bearing, head)
        assert velocity is not None and world.pose is not None  # a fitted velocity needs field positions
        c, s = math.cos(world.pose.theta), math.sin(world.pose.theta)
        robot_velocity = (c * velocity[0] + s * velocity[1], -s * velocity[0] + c * velocity[1])
        meet = intercept((ball.x, ball.y), robot_velocity, RECEIVER_SPEED, REACH)
        return skills.walk_to(meet.x, meet.y, ball.bearing, head)
