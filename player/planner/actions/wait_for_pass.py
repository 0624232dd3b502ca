"""Wait for a pass (issue 17): hold the player's spot on its side of the challenge's band, facing the ball.

Facing the ball matters: a passer does not pass to a mate that looks away (player/planner/passing.py). Near its
spot (within HOME_SLACK by the pose estimate, which wanders by a few decimetres near the middle of the field) the
robot only turns to the ball; farther, it walks back. Halts with BALL_NEAR when the ball lies on this player's
side and it is the one to take it (the role's `mine`), BALL_LOST when the ball is not known, or our own sighting
of it is older than LOOK_AGAIN (the role searches).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from player.planner.actions.action import Action, Cause, Step
from player.planner.basic_skills import BasicSkills
from player.planner.challenge_band import home
from player.planner.world_model import WorldModel

HOME_SLACK = 0.35  # m: this near its spot the robot does not walk
FACING = 0.3  # rad: the ball this near straight ahead is faced
LOOK_AGAIN = 3.0  # s: our own ball unseen this long is searched again (it may lie behind us, unseen)


class WaitForPass(Action):
    """At the player's home spot (player/planner/challenge_band.py), turned to the ball."""

    name = "wait_for_pass"

    def reset(self) -> None:
        super().reset()
        self.mine: Callable[[WorldModel], bool] = lambda world: False  # set by the role

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        ball = world.ball
        if ball is None or (not ball.shared and ball.age > LOOK_AGAIN):
            return Cause.BALL_LOST
        if self.mine(world):
            return Cause.BALL_NEAR
        head = skills.track_ball(ball)
        x, y = home(world.number)
        pose = world.pose
        if pose is not None and math.hypot(x - pose.x, y - pose.y) > HOME_SLACK:
            return skills.walk_to_field(world, x, y, pose.theta + ball.bearing, head)
        if abs(ball.bearing) > FACING:
            return skills.turn_to(ball.bearing, head)
        return skills.stand(head)
