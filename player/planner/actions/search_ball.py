"""Search ball (Fig. 5.2): scan with the head while turning on the spot, towards where the ball was last seen."""

from __future__ import annotations

from player.planner.actions.action import Action, Cause, Step
from player.planner.basic_skills import BasicSkills
from player.planner.world_model import WorldModel


class SearchBall(Action):
    """Halts with SUCCESS once the ball is seen, TIMEOUT after search_time_limit."""

    name = "search_ball"

    @property
    def time_limit(self) -> float:
        return self.params.search_time_limit

    def reset(self) -> None:
        super().reset()
        self.direction = 1.0  # turn counter-clockwise unless the ball was last seen on the right

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        if world.ball is not None and (world.ball.fresh or world.ball.shared):  # seen, or the mates say where
            return Cause.SUCCESS
        if self.started == world.time and world.last_ball is not None:
            self.direction = 1.0 if world.last_ball.bearing >= 0 else -1.0  # memory: which way it went
        return skills.search(self.direction, self.elapsed(world.time))
