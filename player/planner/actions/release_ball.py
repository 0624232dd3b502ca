"""Release ball (issue 15, ball holding): let go of the ball at the chest by stepping back from it.

After a hold's limit (HoldingAction's HOLD_LIMIT) with no kick to play, the ball still lies under the chin:
going after it at once would grab it again and the referee's clock would run on. So the robot walks back at
release_speed for release_time, the head down to where the ball comes into view, then halts with SUCCESS.
"""

from __future__ import annotations

from player.planner.actions.action import Action, Cause, Step
from player.planner.basic_skills import BasicSkills
from player.planner.world_model import WorldModel


class ReleaseBall(Action):
    """Step back off the ball; halts with SUCCESS after release_time."""

    name = "release_ball"

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        p = self.params
        if self.elapsed(world.time) >= p.release_time:
            return Cause.SUCCESS
        return skills.let_go()
