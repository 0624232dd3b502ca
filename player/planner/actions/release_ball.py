"""Release ball (issue 15, ball holding): let go of the ball at the chest by stepping back from it.

After a hold's limit (HoldingAction's HOLD_LIMIT) with no kick to play, the ball still lies under the chin:
going after it at once would grab it again and the referee's clock would run on. So the robot walks back at
release_speed, the head down to where the ball comes into view, for release_time at least and on until the ball is
seen off the chin (action.py's at_chin, the referee's hold grown by our margin), then halts with SUCCESS; a ball not
seen off it by RELEASE_LIMIT release_times (rolled out of view) ends the release too. The walk's own deceleration
decides how soon the ball leaves: a dribble's forward walk takes about half a second to stop, and on a simulated
robot the ball was still within the referee's hold after 0.8 s (tests/test_release_ball_sim.py); halted then, the
role went after it, the grab began a hold of its own from zero while the referee's ran on.
"""

from __future__ import annotations

from player.planner.actions.action import Action, Cause, Step, at_chin
from player.planner.basic_skills import BasicSkills
from player.planner.world_model import WorldModel

RELEASE_LIMIT = 2.0  # release_times: the release ends by then, the ball seen off the chin or not


class ReleaseBall(Action):
    """Step back off the ball; halts with SUCCESS once release_time is over and the ball is seen off the chin (at
    RELEASE_LIMIT release_times whatever is seen)."""

    name = "release_ball"

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        p = self.params
        elapsed = self.elapsed(world.time)
        ball = world.ball
        off = ball is not None and ball.fresh and not at_chin(ball.x, ball.y)
        if elapsed >= RELEASE_LIMIT * p.release_time or (elapsed >= p.release_time and off):
            return Cause.SUCCESS
        return skills.let_go()
