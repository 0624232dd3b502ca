"""The supporter's place (issues 15, 17) on staged worlds: a passing lane ahead of the ball and to its side, where
the attacker at the grab can pass to it (the real pass decision and kick model decide), on the side with fewer
opponents, kept in the field; close in on a scrum, ahead of the ball, clear of the attacker and of opponents; and
the way there goes round the ball. Everything is what the supporter believes: its pose, the ball it sees, the
robots My Environment remembers."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from player.planner.actions.positioning import (
    BALL_CLEARANCE,
    HALF_LENGTH,
    HALF_WIDTH,
    LEFT,
    PLACE_X,
    PLACE_Y,
    RIGHT,
    SCRUM_HOLD,
    SIDE_HOLD,
    SIDE_MARGIN,
    THEIR_AREA_FRONT,
    SupportPosition,
    lane_point,
)
from player.planner.kick_model import load_kick_model
from player.planner.pass_decision import decide_pass, turn_reach
from player.planner.passing import pass_to
from player.planner.penalty_area import AREA_HALF_WIDTH
from player.planner.world_model import OPPONENT_GOAL, SeenRobot, WorldModel
from tests.test_pass_choice import mate, staged
from tests.test_planner import PARAMS, planner, run

MODEL = load_kick_model("kick_forward")
SUPPORTER = (-1.0, 0.5, 0.0)  # m, m, rad: where the supporter believes it stands (field frame)
Point = tuple[float, float]


def view(
    ball: Point,
    opponents: Sequence[Point] = (),
    mates: Sequence[Point] = (),
    time: float = 0.0,
    robot: tuple[float, float, float] = SUPPORTER,
) -> WorldModel:
    """The supporter's view at `time` s: its pose `robot`, the ball seen at `ball` and robots seen at the field
    points `opponents` and `mates` (ours, in our uniform)."""
    world = staged(robot, ball, list(opponents))
    ours = []
    for m in mates:
        x, y = world.to_robot(*m) or (0.0, 0.0)
        ours.append(SeenRobot(x, y, "red", True, 0.0, 0.9))
    robots = tuple(sorted((*world.robots, *ours), key=lambda r: r.distance))
    return dataclasses.replace(world, time=time, robots=robots)


def off_goal_line(ball: Point, place: Point) -> float:
    """rad, CCW: the place's bearing from the ball, off the line from the ball to the opponent goal's centre."""
    goal = math.atan2(OPPONENT_GOAL[1] - ball[1], OPPONENT_GOAL[0] - ball[0])
    return math.remainder(math.atan2(place[1] - ball[1], place[0] - ball[0]) - goal, math.tau)


def place(action: SupportPosition, world: WorldModel) -> tuple[float, float, float]:
    target = action.target(world)
    assert target is not None
    return target


def test_the_supporter_stands_in_a_passing_lane_ahead_of_the_ball_facing_it() -> None:
    for ball in [(0.0, 0.0), (-1.5, 0.4), (1.0, -0.6), (-0.5, -1.0)]:
        x, y, theta = place(SupportPosition(PARAMS), view(ball))
        assert 1.2 <= math.dist((x, y), ball) <= 1.8, (ball, x, y)
        off = abs(off_goal_line(ball, (x, y)))
        assert math.radians(20) <= off <= math.radians(40), (ball, math.degrees(off))
        assert math.dist((x, y), ball) * math.cos(off) > 1.0, "ahead of the ball, towards the goal we attack"
        facing = math.atan2(ball[1] - y, ball[0] - x)
        assert abs(math.remainder(theta - facing, math.tau)) < 1e-9, "facing the ball"


def test_the_attacker_at_the_grab_passes_to_a_mate_in_the_lane_when_an_opponent_stands_before_it() -> None:
    """The attacker behind the ball facing the goal, an opponent in front of the ball: a mate at the supporter's
    place (its own view of the same scene), facing the ball, gets the pass, on either side, and within the turn the
    hold allows by a margin (the real kick model: it pulls 0.05 rad right). The opponent on the goal's line sends the
    lane to the side the kick pulls to (the other lane lies nearer that line); one on that lane's pass line too sends
    it to the other side."""
    attacker, ball = (-0.15, 0.0, 0.0), (0.0, 0.0)
    near, far = (0.75, 0.0), (1.0, 0.0)  # m: an opponent on the goal's line, in front of the ball
    pulled = LEFT if MODEL.direction > 0 else RIGHT  # the side the kick pulls to
    pulled_lane = [(1.2, 1.1 * pulled)]  # an opponent on the pass line of that side's lane
    sides = {}
    for opponents in ([near], [far, *pulled_lane]):
        x, y, theta = place(SupportPosition(PARAMS), view(ball, opponents))
        sides[y > 0] = (x, y)
        world = staged(attacker, ball, opponents)
        decision = decide_pass(world, (mate(3, x, y, theta),), MODEL, PARAMS)
        assert decision is not None and decision.passes, (x, y, decision, pass_to(world, mate(3, x, y, theta), MODEL))
        assert decision.best is not None
        turn = abs(math.remainder(decision.best.heading - attacker[2], math.tau))
        assert turn <= turn_reach(PARAMS) - 0.1, f"turn {turn:.2f} rad, reach {turn_reach(PARAMS):.2f}"
    assert set(sides) == {True, False}, f"both sides: {sides}"


def test_the_lane_is_on_the_side_whose_pass_line_no_opponent_blocks() -> None:
    """An opponent 0.75 m in front of the ball, on the goal's line, stands on the side of the kick's line away from
    the kick's pull (0.05 rad right, kick_forward.kick.toml), nearer that side's lane (29 degrees off the goal's line,
    against 34 on the other; with the old model's pull, 0.13 rad left, 24 against 39): the lane is on the side the
    kick pulls to."""
    action = SupportPosition(PARAMS)
    pulled = LEFT if MODEL.direction > 0 else RIGHT
    y = place(action, view((0.0, 0.0), [(0.75, 0.0)]))[1]
    assert math.copysign(1.0, y) == pulled and action.side == pulled, (y, action.side)


def test_the_old_place_behind_the_ball_got_no_pass() -> None:
    """Issue 17's cause: 1 m behind the ball and 0.7 m to its side a mate is beyond the turn the hold allows."""
    world = staged((-0.15, 0.0, 0.0), (0.0, 0.0), [(0.75, 0.0)])
    behind = (-1.0, 0.7)
    decision = decide_pass(world, (mate(3, *behind, math.atan2(-0.7, 1.0)),), MODEL, PARAMS)
    assert decision is not None and decision.best is None


def test_the_lane_is_on_the_side_with_fewer_opponents_and_the_side_is_kept_a_while() -> None:
    action = SupportPosition(PARAMS)
    ball = (0.0, 0.0)
    left = [(0.8, 0.9), (1.2, 0.5)]  # seen left of the line to the goal
    right = [(p[0], -p[1]) for p in left]
    assert place(action, view(ball, left, time=0.0))[1] < 0, "fewer opponents on the right"
    assert action.side == RIGHT
    assert place(action, view(ball, right, time=SIDE_HOLD - 0.5))[1] < 0, "kept: going over crosses the attacker"
    assert place(action, view(ball, right, time=SIDE_HOLD + 0.1))[1] > 0, "then the freer side"
    assert action.side == LEFT
    assert place(action, view(ball, [], time=2 * SIDE_HOLD + 1.0))[1] > 0, "a tie keeps the side held"


def test_near_a_side_line_the_lane_is_on_the_field_side_and_inside_the_field() -> None:
    """Two opponents on the field side of the ball (in the field), none on the line's side: the lane is on the field
    side all the same, the in-field rule beating the opponent count."""
    for ball, side in [((0.0, 1.5), RIGHT), ((0.5, -1.6), LEFT)]:
        action = SupportPosition(PARAMS)
        many = [(ball[0] + 0.7, ball[1] + side * 0.6), (ball[0] + 1.2, ball[1] + side * 0.3)]  # crowd the field side
        x, y, _ = place(action, view(ball, many))
        assert action.side == side, (ball, x, y)
        assert abs(y) <= HALF_WIDTH - SIDE_MARGIN + 1e-9
    x, y, _ = place(SupportPosition(PARAMS), view((2.2, 0.3)))  # by the opponent goal
    assert x <= HALF_LENGTH - SIDE_MARGIN + 1e-9 and abs(y) <= HALF_WIDTH - SIDE_MARGIN + 1e-9


def held_place(ball: Point, side: float, opponents: Sequence[Point] = (), mates: Sequence[Point] = ()) -> Point:
    """The supporter's place for `ball` with the lane's side `side` held (just chosen)."""
    action = SupportPosition(PARAMS)
    action.side, action.side_since = side, 0.0
    x, y, _ = place(action, view(ball, opponents, mates))
    return x, y


def test_near_the_opponent_goal_the_place_is_ahead_of_the_ball_beside_their_area_and_off_the_ball() -> None:
    """Balls all over the attacking third, either side held: the lane's point there lies past their goal line or
    in their penalty area (the area is their goalie's, and a robot in it blocks the lanes to the goal), and the
    old clamp to the field put it there or behind the ball (the attacker's way round it). The place: in the field,
    out of their area grown by the keep-out margin, never behind the ball (level with it where the field ends); a
    scrum place too; a lane's never nearer the ball than the scrum's close-in distance."""
    margin = PARAMS.penalty_area_margin
    moved = 0
    for i in range(17):
        for j in range(-8, 9):
            ball = (1.0 + 0.1 * i, 0.2 * j)
            for side in (LEFT, RIGHT):
                line = math.atan2(OPPONENT_GOAL[1] - ball[1], OPPONENT_GOAL[0] - ball[0]) + MODEL.direction
                raw = lane_point(ball, line, side, PARAMS.supporter_distance, PARAMS.supporter_angle)
                scrum = [(ball[0] + 0.15, ball[1] - 0.15)], [(ball[0] - 0.15, ball[1])]  # an opponent, our attacker
                lane = held_place(ball, side)
                for x, y in (lane, held_place(ball, side, *scrum)):
                    where = (ball, side, (round(x, 2), round(y, 2)))
                    assert x <= PLACE_X + 1e-9 and abs(y) <= PLACE_Y + 1e-9, where
                    assert x <= THEIR_AREA_FRONT - margin + 1e-9 or abs(y) >= AREA_HALF_WIDTH + margin - 1e-9, where
                    assert x >= min(ball[0], PLACE_X) - 1e-9, where
                assert math.dist(lane, ball) >= PARAMS.supporter_scrum_distance - 1e-9, (ball, side, lane)
                moved += math.dist(raw, lane) > 1e-6
    assert moved > 100, "the grid reaches where the lane's point is not a place (so the test can fail)"


def test_by_their_goal_line_the_lanes_go_beside_their_area_ahead_of_the_ball() -> None:
    """The review's cases: a ball at (2.0, 0.5) put the left lane in their area at (2.4, 0.4); a ball at (2.4, 1.0)
    put the right lane behind it at (2.0, -0.45). Now beside the area, as far up as the field allows, each lane on
    its own side where that is not at the ball: at (2.0, 0.5) the left one's side, (2.4, 0.8), lies 0.5 m from the
    ball, in the attacker's play, so it goes across the goal mouth."""
    edge = AREA_HALF_WIDTH + PARAMS.penalty_area_margin
    assert held_place((2.0, 0.5), LEFT) == (PLACE_X, -edge)
    right = held_place((2.0, 0.5), RIGHT)
    assert right[0] > 2.0 and right[1] <= -edge, right
    for side in (LEFT, RIGHT):
        x, y = held_place((2.4, 1.0), side)
        assert math.isclose(x, PLACE_X) and abs(y) >= edge, (side, x, y)
    left, right = held_place((1.7, 0.0), LEFT), held_place((1.7, 0.0), RIGHT)
    assert left[1] >= edge and right[1] <= -edge and min(left[0], right[0]) > 1.7, (left, right)


def test_in_a_scrum_the_supporter_closes_in_ahead_of_the_ball_clear_of_the_attacker_and_the_opponents() -> None:
    """Our attacker at the ball (behind it), two opponents at it: the supporter comes to 0.6-0.8 m from the ball on
    the goal's side, never nearer our attacker than it keeps from a mate at the ball, nor in pushing reach of an
    opponent; the scrum over for SCRUM_HOLD s, it goes back to the lane."""
    action = SupportPosition(PARAMS)
    ball = (0.5, 0.2)
    attacker = (0.35, 0.2)
    scrum = [(0.7, 0.15), (0.55, 0.4)]
    x, y, _ = place(action, view(ball, scrum, [attacker], time=0.0))
    assert action.scrum
    assert 0.6 <= math.dist((x, y), ball) <= 0.8, (x, y)
    assert x > ball[0] + 0.3, "on the side towards the opponent goal"
    assert math.dist((x, y), attacker) >= PARAMS.mate_keep_distance
    reach = PARAMS.push_distance + PARAMS.push_margin
    assert all(math.dist((x, y), o) > reach for o in scrum)
    assert abs(off_goal_line(ball, (x, y))) > math.radians(20), "off the attacker's line to the goal"
    x, y, _ = place(action, view(ball, [], [attacker], time=SCRUM_HOLD - 0.1))
    assert action.scrum, "a scrum hidden a moment still is one"
    x, y, _ = place(action, view(ball, [], [attacker], time=SCRUM_HOLD + 0.1))
    assert not action.scrum and math.dist((x, y), ball) > 1.2, "back in the lane"


def test_no_scrum_without_our_attacker_at_the_ball_and_a_taken_scrum_place_is_left_for_the_lane() -> None:
    ball = (0.5, 0.2)
    action = SupportPosition(PARAMS)
    place(action, view(ball, [(0.7, 0.15)]))
    assert not action.scrum, "opponents at the ball, no mate: the attacker's to play (or ours by the auction)"
    action = SupportPosition(PARAMS)
    x, y, _ = place(action, view(ball, [(0.7, 0.15)], [(0.35, 0.2)]))
    assert action.scrum
    line = math.atan2(-ball[1], OPPONENT_GOAL[0] - ball[0]) + MODEL.direction
    close = PARAMS.supporter_scrum_distance, PARAMS.supporter_scrum_angle
    both = [lane_point(ball, line, side, *close) for side in (LEFT, RIGHT)]
    assert math.dist((x, y), both[0 if action.side == LEFT else 1]) < 1e-9
    taken = SupportPosition(PARAMS)
    x, y, _ = place(taken, view(ball, [(0.7, 0.15), *both], [(0.35, 0.2)]))
    assert not taken.scrum and math.dist((x, y), ball) > 1.2, "opponents on the scrum places: the lane"


def test_the_way_to_a_place_ahead_goes_round_the_ball() -> None:
    """From behind the ball to the lane ahead, the straight way passes the ball: the walk goes by a point beside it,
    at least BALL_CLEARANCE from it; from beside the ball the way is straight."""
    action = SupportPosition(PARAMS)
    ball = (0.0, 0.0)
    behind = view(ball, robot=(-1.2, 0.05, 0.0))
    x, y, _ = place(action, behind)
    via = action.way(behind, (x, y))
    assert via != (x, y) and math.dist(via, ball) >= BALL_CLEARANCE
    beside = view(ball, robot=(0.3, 1.0, 0.0))
    assert action.way(beside, (x, y)) == (x, y)


def test_a_supporter_behind_the_ball_walks_up_the_field_to_its_lane() -> None:
    """The real planner, player 4 (the supporter by number, no mate heard): from behind the ball it walks forward."""
    p = planner()
    robot = (-1.5, -0.3, 0.0)
    t, request = run(p, 1.0, 0.0, robot=robot, ball=(0.0, 0.0), number=4)
    assert p.state is not None and p.state.role == "supporter" and p.state.action == "support_position"
    assert request.forward > 0.1, request
