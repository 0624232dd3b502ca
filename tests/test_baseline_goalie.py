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


def distance_to_segment(point: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    """m from `point` to the nearest point of the segment from `a` to `b`."""
    (px, py), (ax, ay), (bx, by) = point, a, b
    t = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / ((bx - ax) ** 2 + (by - ay) ** 2)
    t = min(1.0, max(0.0, t))
    return math.hypot(px - (ax + t * (bx - ax)), py - (ay + t * (by - ay)))


def crossing(a: tuple[float, float], b: tuple[float, float], x: float) -> tuple[float, float]:
    """The point of the segment from `a` to `b` at abscissa `x` (m), which lies between theirs."""
    t = (x - a[0]) / (b[0] - a[0])
    assert 0.0 <= t <= 1.0, "the segment does not reach x"
    return a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])


# Balls in front of the goalie's line whose segment to the goal centre crosses it inside the goal, on both sides.
@pytest.mark.parametrize("ball", [(-1.0, 0.8), (-2.0, -0.5), (1.5, 0.1), (0.0, -1.5), (-2.3, 0.6), (-2.4, -0.5)])
def test_the_target_is_where_the_segment_from_the_goal_centre_to_the_ball_crosses_the_goalie_line(ball):
    x, y, theta = line_target(ball, DEPTH)
    assert x == pytest.approx(LINE_X)  # on the goalie's line
    assert distance_to_segment((x, y), OWN_GOAL, ball) < 1e-9, (x, y)  # between the goal centre and the ball
    assert abs(y) < field.GOAL_WIDTH / 2 and (y > 0) == (ball[1] > 0)  # inside the goal, on the ball's side
    assert theta == pytest.approx(math.atan2(ball[1] - y, ball[0] - x))  # facing the ball


# Balls whose segment crosses the line beyond a post (wide, or between the goal line and the goalie's line).
@pytest.mark.parametrize("ball", [(-2.4, 1.7), (-2.4, -1.7), (-2.6, 1.2), (-2.6, -1.2), (-2.0, 1.6)])
def test_a_ball_wide_of_the_goal_puts_the_target_at_the_post_on_its_side(ball):
    x, y, theta = line_target(ball, DEPTH)
    assert (x, y) == pytest.approx((LINE_X, math.copysign(field.GOAL_WIDTH / 2, ball[1])))
    assert theta == pytest.approx(math.atan2(ball[1] - y, ball[0] - x))


def test_without_a_ball_or_with_one_behind_the_middle_of_the_goal_the_target_is_the_middle_of_the_line():
    assert line_target(None, DEPTH) == (LINE_X, 0.0, 0.0)
    assert line_target((-2.9, 0.0), DEPTH)[:2] == pytest.approx((LINE_X, 0.0))  # behind the goal line


def test_the_simple_goalie_keeps_between_the_ball_and_the_goal_centre_in_the_simulator():
    arrive = PlannerParams.load().arrive_distance
    goalie = SimpleGoalie()
    with PlannerTrial((LINE_X, 0.0, 0.0), (-2.0, 0.9), seed=5, number=1, planner=goalie) as trial:
        for side, ball in ((1.0, (-2.0, 0.9)), (-1.0, (-2.0, -0.9))):
            trial.body.place_ball(*ball, 0.0, 0.0)
            trial.run(WALK)
            robot = trial.truth().robot
            x, y = crossing(OWN_GOAL, ball, LINE_X)  # of the true ball's segment: 0.26 m to the ball's side
            assert side * robot.y > 0.1, f"it moved to the ball's side: y {robot.y:.2f} m for the ball at {ball}"
            assert math.hypot(robot.x - x, robot.y - y) <= arrive + SLACK, (robot, (x, y))
            target = goalie.last_target  # from ME's ball and its own pose: near the truth's crossing
            assert target is not None and math.hypot(target[0] - x, target[1] - y) < SLACK, target
