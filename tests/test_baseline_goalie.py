"""The simple goalie (station.baseline_goalie), the goalie bench's baseline: on its line between ball and goal centre.

In the simulator with the whole player (camera, vision, My Environment, S-Loc, the motion engine); it
sees only the robot's own estimates, and the truth judges where it stands.
"""

from __future__ import annotations

import math

import pytest

from player.planner.params import PlannerParams
from player.planner.world_model import OWN_GOAL
from protocol import field
from station.baseline_goalie import SimpleGoalie, line_target
from station.planner_trial import PlannerTrial

pytestmark = pytest.mark.timeout(300)
DEPTH = PlannerParams.load().goalie_depth  # m
LINE_X = OWN_GOAL[0] + DEPTH  # m, field frame
WALK = 7.0  # s simulated for each ball place: ample for 0.5 m sideways
SLACK = 0.1  # m the robot may stand off its target beyond the arrival distance (pose estimate and walk errors)


@pytest.mark.parametrize("ball", [(-1.0, 0.8), (-2.0, -0.5), (1.5, 0.1), (-2.6, 1.2), (-2.9, 0.0)])
def test_the_target_is_where_the_line_from_the_goal_centre_to_the_ball_crosses_the_goalie_line(ball):
    x, y, theta = line_target(ball, DEPTH)
    assert x == pytest.approx(LINE_X)
    on_segment = (ball[1] - OWN_GOAL[1]) * DEPTH - (y - OWN_GOAL[1]) * max(ball[0] - OWN_GOAL[0], 0.05)
    assert abs(y) == pytest.approx(field.GOAL_WIDTH / 2) or on_segment == pytest.approx(0.0, abs=1e-9)
    assert abs(y) <= field.GOAL_WIDTH / 2
    assert theta == pytest.approx(math.atan2(ball[1] - y, ball[0] - x))
    assert line_target(None, DEPTH) == (LINE_X, 0.0, 0.0)


def test_the_simple_goalie_keeps_between_the_ball_and_the_goal_centre_in_the_simulator():
    arrive = PlannerParams.load().arrive_distance
    goalie = SimpleGoalie()
    with PlannerTrial((LINE_X, 0.0, 0.0), (-2.0, 0.9), seed=5, number=1, planner=goalie) as trial:
        for side, ball in ((1.0, (-2.0, 0.9)), (-1.0, (-2.0, -0.9))):
            trial.body.place_ball(*ball, 0.0, 0.0)
            trial.run(WALK)
            robot = trial.truth().robot
            x, y, _ = line_target(ball, DEPTH)  # from the true ball: about 0.26 m to the ball's side
            assert side * robot.y > 0.1, f"it moved to the ball's side: y {robot.y:.2f} m for the ball at {ball}"
            assert math.hypot(robot.x - x, robot.y - y) <= arrive + SLACK, (robot, (x, y))
            assert goalie.last_target is not None  # from ME's ball and its own pose: near the truth's target
            assert math.hypot(goalie.last_target[0] - x, goalie.last_target[1] - y) < SLACK, goalie.last_target
