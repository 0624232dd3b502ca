"""Align to goal (Sec. 5.1.3's example): turn about the ball held at the chest until the goal is ahead.

Its operations: turn (walking sideways about the ball, so it stays at the chest), keep the ball,
check the goal. It remembers when the hold began (at the grab: HoldingAction); past the holding limit
(planner.toml's, within the league's 3 s) it halts with HOLD_LIMIT and the role lets the ball go, as the
report asks. The head looks towards the
goal, so that the goal is seen as soon as the turn brings it into view.
"""

from __future__ import annotations

import math

from player.planner.actions.action import Cause, HoldingAction, Step
from player.planner.basic_skills import BasicSkills, clamp
from player.planner.world_model import Ball, WorldModel

AT_CHEST = Ball(0.15, 0.0, (0.0, 0.0), 1.0)  # where a held, unseen ball is taken to be (m, robot frame)


class AlignToGoal(HoldingAction):
    """Halts with SUCCESS (aligned), HOLD_LIMIT, FAILED (no goal known, or the ball got away)."""

    name = "align_to_goal"

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        p = self.params
        bearing = world.goal_bearing()
        if bearing is None:
            return Cause.FAILED
        if abs(bearing) <= p.align_tolerance:
            return Cause.SUCCESS
        ball = world.ball
        if ball is not None and ball.fresh and ball.distance > p.dribble_lost:
            return Cause.FAILED  # it is no longer at the chest
        held = ball if ball is not None and ball.fresh else AT_CHEST
        goal = world.target_goal
        assert goal is not None
        head = skills.look(math.hypot(*goal), bearing)
        return skills.orbit(held, clamp(p.turn_gain * bearing, p.orbit_turn), head)
