"""Dribble (our addition to Fig. 5.2): walk the ball at the chest towards the goal until it is in kick range.

Steering is gentle (dribble_turn), or the ball rolls off the chest. The referee takes a ball under the
chin for held, pushed or not, so the holding limit applies (HoldingAction: time since the grab, and the
distance carried). The head looks at the goal,
so My Environment keeps seeing it (and localization the landmarks near it). With no kick configured
(or `stop_distance` set to 0 by the role) the robot dribbles into the goal.
"""

from __future__ import annotations

import math

from player.planner.actions.action import Cause, HoldingAction, Step
from player.planner.basic_skills import BasicSkills, clamp
from player.planner.world_model import WorldModel

OFF_CENTRE = 0.09  # m: a ball seen this far to the side of the chest is no longer dribbled


class Dribble(HoldingAction):
    """Halts with SUCCESS (goal in kick range), FAILED (ball off the chest, or no goal known), HOLD_LIMIT or
    TIMEOUT."""

    name = "dribble"

    @property
    def time_limit(self) -> float:
        return self.params.dribble_time_limit

    def reset(self) -> None:
        super().reset()
        self.stop_distance = self.params.kick_range if self.params.kick_action else 0.0  # m from the goal

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        p = self.params
        goal = world.target_goal
        if goal is None:
            return Cause.FAILED
        distance, bearing = math.hypot(*goal), math.atan2(goal[1], goal[0])
        if distance <= self.stop_distance:
            return Cause.SUCCESS
        ball = world.ball
        if ball is not None and ball.fresh and (ball.distance > p.dribble_lost or abs(ball.y) > OFF_CENTRE):
            return Cause.FAILED
        turn = clamp(p.turn_gain * bearing, p.dribble_turn)
        return skills.walk(p.dribble_speed, 0.0, turn, skills.look(distance, bearing))
