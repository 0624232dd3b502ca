"""The simple goalie: the baseline our goalie is measured against (tests/bench/planner.py), besides a statue.

It keeps itself on the goalie's line (planner.toml's goalie_depth in front of our goal line) where
the line from our goal centre to the ball crosses it, within the goal's width, facing the ball, and
watches the ball; without a ball it holds the middle of the line and scans. That is all: unlike
our goalie (player/planner/roles/table_role.py, GuardGoal) it does not move to where a shot will cross
the line, never leaves the line to clear the ball, and keeps glancing at the landmarks even while a
shot is on its way (our goalie then keeps its eyes on the ball).

It sees only what the robot sees, the PlannerInputs the Core gives any planner: My Environment's
ball and the robot's own pose estimate, never the simulator's truth; and it drives the same motion
engine through MotionRequests, with the player's own walking skill (BasicSkills.walk_to_field) and
its way of holding a position (KeepPosition: arrive, and stand until the target moves away), and
its way of watching the ball (BasicSkills.watch: the head tracker planner.toml names, with glances
at the far field now and then, without which the pose estimate drifts), so that what differs from
our goalie is the decision alone. It plays in every game state and ignores penalties: the bench
only plays it.
"""

from __future__ import annotations

import math

from player.planner.actions.positioning import FieldPose, KeepPosition
from player.planner.basic_skills import BasicSkills
from player.planner.head_tracking import make_tracker
from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.world_model import OWN_GOAL, BallMemory, WorldModel
from protocol import field
from protocol.messages import HeadRequest, MotionRequest, PlannerState

NEAREST_BALL_X = 0.05  # m: a ball this near our goal line (or behind it) counts as this far in front of it


def line_target(ball: tuple[float, float] | None, depth: float) -> FieldPose:
    """Where the simple goalie stands for a ball at `ball` (field frame, m; None: unknown), `depth` m out.

    On the line x = goal line + depth, where the segment from our goal centre to the ball crosses it,
    clipped to the goal's width; facing the ball (the field's +x without one).
    """
    x = OWN_GOAL[0] + depth
    if ball is None:
        return x, 0.0, 0.0
    bx, by = ball
    y = OWN_GOAL[1] + (by - OWN_GOAL[1]) * depth / max(bx - OWN_GOAL[0], NEAREST_BALL_X)
    y = max(-field.GOAL_WIDTH / 2, min(field.GOAL_WIDTH / 2, y))
    return x, y, math.atan2(by - y, bx - x)


class HoldTheLine(KeepPosition):
    """The simple goalie's only action: hold `line_target` of the ball's field position, watching the ball."""

    name = "hold_the_line"

    def target(self, world: WorldModel) -> FieldPose | None:
        ball = world.ball.field_position if world.ball is not None else None
        return line_target(ball, self.params.goalie_depth)


class SimpleGoalie:
    """A planner (`step(PlannerInputs) -> MotionRequest`, as the Core wants) that only holds the line."""

    def __init__(self, params: PlannerParams | None = None) -> None:
        """`params` (goalie_depth, walking limits, arrival) default to player/config/planner.toml."""
        self.params = params if params is not None else PlannerParams.load()
        self.skills = BasicSkills(self.params, make_tracker(self.params.head_tracker))
        self.memory = BallMemory()
        self.action = HoldTheLine(self.params)
        self.head = HeadRequest(scan=True)  # the Core's head commands set this; the goalie ignores them
        self.state: PlannerState | None = None  # nothing for the planner monitor
        self.last_target: FieldPose | None = None  # for tests and the curious

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        """The motion request for this camera frame."""
        world = WorldModel.build(inputs, self.memory, self.params.ball_lost_time)
        self.skills.clock = inputs.time
        self.last_target = self.action.target(world)
        step = self.action.step(world, self.skills)
        assert isinstance(step, MotionRequest), step  # HoldTheLine never halts (no ball-near zone, no time limit)
        return step
