"""The pass choice (player/planner/passing.py) on staged positions: a pass goes to the mate who can meet the ball,
never through an opponent, never to a mate looking away, lost, fallen or out of reach."""

from __future__ import annotations

import dataclasses
import math

from player.planner.kick_model import KickModel, load_kick_model
from player.planner.passing import (
    LANE_CLEARANCE,
    LANE_NEAR,
    LANE_WIDENS,
    PassChoice,
    choose_pass,
    in_lane,
    lane_clearance,
    pass_to,
)
from player.planner.team_view import MateState
from player.planner.world_model import Ball, SeenRobot, WorldModel
from protocol.angles import wrap
from protocol.messages import GameState, PoseEstimate
from protocol.teammessage import TeamMessage

MODEL = KickModel(direction=-0.05, travel=2.0, direction_spread=0.04, travel_spread=0.1, runs=5)


def staged(robot: tuple[float, float, float], ball: tuple[float, float], opponents=()) -> WorldModel:
    """Our view with the pose estimate `robot` (field frame), the ball seen at `ball` (field frame) and opponents
    seen at the field points `opponents`."""
    x, y, th = robot
    pose = PoseEstimate(0.0, x, y, th, 0.9, "sloc")
    base = WorldModel(0.0, GameState("PLAYING"), 2, 5, pose, None, None, None, None)
    rx, ry = base.to_robot(*ball) or (0.0, 0.0)
    seen = Ball(rx, ry, (0.0, 0.0), 0.0, ball)
    robots = []
    for o in opponents:
        ox, oy = base.to_robot(*o) or (0.0, 0.0)
        robots.append(SeenRobot(ox, oy, "blue", False, 0.0, 0.9))
    return WorldModel(0.0, GameState("PLAYING"), 2, 5, pose, seen, seen, None, None, tuple(robots))


def mate(number: int, x: float, y: float, theta: float, **kw) -> MateState:
    return MateState(TeamMessage(5, number, x, y, theta, kw.pop("confidence", 0.8), **kw), 0.2)


def test_a_pass_goes_to_the_mate_who_faces_the_ball_within_the_kicks_reach() -> None:
    world = staged((-1.0, 0.0, 0.0), (-0.85, 0.0))
    near = mate(3, 0.9, 0.4, math.pi)  # 1.8 m away, facing the ball: the ball rolls through its place
    far = mate(4, 1.2, -1.5, 2.5)  # farther than the kick sends it, and a long walk
    choice = choose_pass(world, (far, near), MODEL)
    assert choice is not None and choice.mate == 3
    assert math.dist(choice.target, (0.9, 0.4)) < 1e-9 and choice.walk == 0.0
    bearing = math.atan2(0.4, 0.9 + 0.85)
    assert math.isclose(choice.heading, bearing + 0.05), "aimed off by the kick's own direction"
    assert 0 < choice.time < 10


def test_no_pass_through_an_opponent_but_past_one_off_the_line() -> None:
    mates = (mate(3, 0.9, 0.0, math.pi),)
    assert choose_pass(staged((-1.0, 0.0, 0.0), (-0.85, 0.0), opponents=[(0.0, 0.1)]), mates, MODEL) is None
    assert pass_to(staged((-1.0, 0.0, 0.0), (-0.85, 0.0), [(0.0, 0.1)]), mates[0], MODEL) == "opponent near the line"
    assert choose_pass(staged((-1.0, 0.0, 0.0), (-0.85, 0.0), opponents=[(0.0, 0.8)]), mates, MODEL) is not None


def test_an_opponent_at_the_ball_beside_or_behind_it_is_in_the_scrum_not_on_the_line() -> None:
    """Issue 17 in matches: an opponent always stands within LANE_CLEARANCE of the ball in a scrum. Beside the ball
    (0.1 m out along the pass, 0.2 m off it), or behind it, the kicked ball is past it in a blink: no block. On
    the path just ahead of the ball (its body in the way), or off the path by less than LANE_CLEARANCE farther out
    (time to step in), it blocks."""
    mates = (mate(3, 0.9, 0.0, math.pi),)
    ball = (-0.85, 0.0)
    for scrum in [(-0.75, 0.23), (-0.85, -0.22), (-1.05, 0.0), (-0.95, 0.25)]:  # beside, beside, behind, behind
        choice = pass_to(staged((-1.0, 0.0, 0.0), ball, opponents=[scrum]), mates[0], MODEL)
        assert isinstance(choice, PassChoice), (scrum, choice)
    for blocking in [(-0.7, 0.05), (-0.55, -0.2), (-0.25, 0.3), (1.2, 0.2)]:  # on the path, then ever wider
        assert pass_to(staged((-1.0, 0.0, 0.0), ball, [blocking]), mates[0], MODEL) == "opponent near the line"


def test_the_lane_narrows_to_a_body_at_the_ball_and_widens_to_the_clearance() -> None:
    ball, end = (0.0, 0.0), (2.0, 0.0)
    assert lane_clearance(0.0) == LANE_NEAR and lane_clearance(LANE_WIDENS) == lane_clearance(5.0) == LANE_CLEARANCE
    assert in_lane((0.1, LANE_NEAR - 0.01), ball, end) and not in_lane((0.01, LANE_NEAR + 0.01), ball, end)
    assert in_lane((1.0, -(LANE_CLEARANCE - 0.01)), ball, end) and not in_lane((1.0, LANE_CLEARANCE + 0.01), ball, end)
    assert in_lane((2.2, 0.2), ball, end) and not in_lane((2.4, 0.0), ball, end)  # where the ball stops
    assert not in_lane((-0.05, 0.0), ball, end) and not in_lane((0.5, 0.0), ball, ball)  # behind it; no path


def test_no_pass_to_a_mate_looking_away_lost_fallen_or_out_of_reach() -> None:
    world = staged((-1.0, 0.0, 0.0), (-0.85, 0.0))
    assert pass_to(world, mate(3, 0.9, 0.0, 0.0), MODEL) == "looking away"  # facing the far goal, the ball behind
    assert pass_to(world, mate(3, 0.9, 0.0, math.pi, confidence=0.1), MODEL) == "stale or lost"
    assert pass_to(world, mate(3, 0.9, 0.0, math.pi, fallen=True), MODEL) == "fallen or penalised"
    assert pass_to(world, mate(3, 2.6, 0.0, math.pi), MODEL) == "out of reach"  # 3.45 m: the ball stops 2 m out
    assert pass_to(world, mate(3, 0.9, 0.0, math.pi), MODEL, allowed=lambda m, p: False) == "not allowed"
    assert choose_pass(world, (), MODEL) is None


def test_the_shipped_forward_kick_passes_across_the_challenge_band() -> None:
    """With the measured model: a robot 0.9 m behind the band passes to a mate 0.9 m beyond it."""
    world = staged((-0.95, 0.3, -0.2), (-0.8, 0.27))
    choice = choose_pass(world, (mate(2, 0.9, -0.2, math.pi),), load_kick_model("kick_forward"))
    assert choice is not None and choice.target[0] > 0.5


def test_a_mate_seen_is_passed_to_where_it_is_seen_whatever_our_heading_error() -> None:
    """The staged game's case: we stand behind the ball facing the goal, an opponent 0.8 m beyond the ball, the
    mate ahead to the left (its line from the ball clears the opponent by 0.46 m). Our pose estimate's heading is
    0.2 rad off: by the mate's word alone the opponent seems 0.3 m off the line. Seen, the pass is laid to the mate
    as the eyes see it, relative to the ball and the opponent seen the same way."""
    truth, believed = (0.25, 0.0, 0.0), (0.36, -0.01, 0.2)
    ball, opponent, mate_at = (0.45, 0.0), (1.25, 0.0), (1.6, 0.8)

    def robot_frame(p: tuple[float, float]) -> tuple[float, float]:  # as the robot at `truth` sees the point
        x, y, th = truth
        dx, dy = p[0] - x, p[1] - y
        return dx * math.cos(th) + dy * math.sin(th), -dx * math.sin(th) + dy * math.cos(th)

    pose = PoseEstimate(0.0, *believed, 0.9, "sloc")
    base = WorldModel(0.0, GameState("PLAYING"), 2, 5, pose, None, None, None, None)
    bx, by = robot_frame(ball)
    seen_ball = Ball(bx, by, (0.0, 0.0), 0.0, base.to_field(bx, by))
    opponent_seen = SeenRobot(*robot_frame(opponent), "blue", False, 0.0, 0.9)
    mate_seen = SeenRobot(*robot_frame(mate_at), "red", True, 0.0, 0.9)
    told = mate(3, *mate_at, math.atan2(ball[1] - mate_at[1], ball[0] - mate_at[0]))
    blind = WorldModel(0.0, GameState("PLAYING"), 2, 5, pose, seen_ball, seen_ball, None, None, (opponent_seen,))
    assert pass_to(blind, told, MODEL) == "opponent near the line"  # the mate's word against our skewed view
    seeing = dataclasses.replace(blind, robots=(opponent_seen, mate_seen))
    choice = pass_to(seeing, told, MODEL)
    assert isinstance(choice, PassChoice), choice
    turn = wrap(choice.heading + MODEL.direction - believed[2])  # the turn the robot makes, in its own frame
    assert math.isclose(turn, math.atan2(mate_at[1] - ball[1], mate_at[0] - ball[0]) - truth[2], abs_tol=0.03)
