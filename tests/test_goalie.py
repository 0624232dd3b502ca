"""The goalie's guard and block (issue 15; actions/positioning.py's GuardGoal, roles/table_role.py's GOALIE) on staged
scenes: synthetic inputs as My Environment and the localization would give them (tests/test_planner.py's `scene`),
no simulator. The bench (tests/bench/planner.py --only goalie) measures the saves."""

from __future__ import annotations

import math

import pytest

from player.planner.actions.positioning import (
    BLOCK_X,
    SHOT_HOLD,
    SHOT_LONGEST,
    SHOT_ON_GOAL,
    STANCE_SWITCH,
    GuardGoal,
)
from player.planner.world_model import OWN_GOAL, BallMemory, WorldModel
from protocol import field
from protocol.messages import MotionRequest
from tests.test_planner import FRAME, PARAMS, causes, planner, scene


def approx(value: float) -> object:
    return pytest.approx(value, abs=0.01)  # m or rad


GUARD = (OWN_GOAL[0] + PARAMS.goalie_depth, 0.0, 0.0)  # m, m, rad: the middle of the goalie's line, facing the field


def shot(
    p: object, start: float, ball: tuple[float, float], velocity: tuple[float, float], frames: int, **changes: object
) -> tuple[float, list[MotionRequest]]:
    """Goalie `p` at GUARD (or `robot` in `changes`) sees the ball roll from `ball` at `velocity` (m/s, field frame)
    for `frames` frames from `start` s; the time after and the requests."""
    robot = changes.pop("robot", GUARD)
    t, out = start, []
    for i in range(frames):
        place = (ball[0] + velocity[0] * i * FRAME, ball[1] + velocity[1] * i * FRAME)
        out.append(p.step(scene(t, robot, place, ball_velocity=velocity, number=1, **changes)))  # type: ignore[attr-defined]
        t += FRAME
    return t, out


def test_a_shot_lost_from_sight_at_the_goalies_feet_is_blocked_on_not_run_at_and_a_ball_lying_still_is_cleared():
    """In the bench the ball vanishes from the camera in its last 0.3 m to the goalie (it rolls under the head) and
    My Environment then gives its velocity as nought: the goalie went to the ball (go_to_ball, walking forward and
    turning) while it rolled on into the goal beside it. It blocks on until the ball has had time to pass."""
    p = planner()
    t, _ = shot(p, 0.0, (-1.0, 0.0), (0.0, 0.0), 10)  # the ball lies still: the goalie on its line, guarding
    ball, velocity = (-1.5, 0.25), (-1.5, 0.0)  # passes the goalie's line 0.25 m to its left
    t, requests = shot(p, t, ball, velocity, 15)  # 0.5 s: seen to 0.5 m from the goalie
    assert p.state.action == "guard_goal" and requests[-1].left > 0.1  # blocking: stepping left
    for _ in range(12):  # 0.4 s unseen: the ball rolls on past it (My Environment remembers it still, unmoving)
        request = p.step(scene(t, GUARD, None, number=1))
        t += FRAME
        assert p.state.action == "guard_goal", causes(p)
        assert request.left > 0.1, "it steps on towards the shot's line"
    assert all(cause != "ball near" for _, cause, _ in causes(p))
    for _ in range(int(1.0 / FRAME)):  # the ball seen again, lying still beside it: the shot is over, it clears it
        p.step(scene(t, GUARD, (-2.3, 0.2), number=1))
        t += FRAME
    assert causes(p)[-1] == ("guard_goal", "ball near", "go_to_ball")


def test_a_ball_rolling_at_the_goalie_inside_its_clearing_zone_is_blocked_not_run_at():
    """A ball rolling at the goalie from within goalie_clear_distance: before its places span enough to fit the shot's
    line (SHOT_SPAN) the goalie neither runs at it nor glances away; then it blocks."""
    p = planner()
    ball = (-1.95, 0.2)  # 0.78 m from our goal's centre: the goalie's to clear, were it still
    assert math.dist(ball, OWN_GOAL) < PARAMS.goalie_clear_distance
    _, requests = shot(p, 6.1, ball, (-1.2, -0.1), 12)  # t 6.1 s: in the glance window (BasicSkills.watch)
    assert all(cause != "ball near" for _, cause, _ in causes(p)), causes(p)
    assert p.state.action == "guard_goal"
    assert not any(r.head.scan for r in requests), "the head stays on a ball rolling at the goalie"
    assert requests[-1].left > 0.1  # the shot passes 0.1 m to the goalie's left at its line: stepping there


def test_the_block_walks_to_the_shots_line_by_its_nearest_point_forward_or_back_as_well_as_sideways():
    """A goalie turned from a shot's way (goalie_stance_angle) reaches the line sooner with its faster forward walk:
    it walks to the line's point nearest to it, not only sideways."""
    turned = (GUARD[0], 0.0, -1.0)  # turned 57 degrees right; the shot along -x passes 0.2 m to its (field) left
    guard = GuardGoal(PARAMS)
    for i in range(8):
        place = (-1.5 - 1.5 * i * FRAME, 0.2)
        world = WorldModel.build(
            scene(i * FRAME, turned, place, ball_velocity=(-1.5, 0.0), number=1), BallMemory(), PARAMS.ball_lost_time
        )
        point = guard.crossing(world)
    assert point is not None
    # the line's nearest point (GUARD[0], 0.2) in the robot frame: 0.2 sin(1) back, 0.2 cos(1) left
    assert point == (approx(-0.2 * math.sin(1.0)), approx(0.2 * math.cos(1.0)))


def test_the_goalie_stands_turned_from_the_ball_towards_the_fields_middle_and_keeps_its_side_near_the_middle():
    angle = 1.0
    guard = GuardGoal(planner(goalie_stance_angle=angle).params)

    def heading(ball: tuple[float, float]) -> tuple[float, float]:
        """The guard pose's heading, and the ball's direction from the guard point (rad, field frame)."""
        world = WorldModel.build(scene(0.0, GUARD, ball, number=1), BallMemory(), PARAMS.ball_lost_time)
        x, y, theta = guard.target(world)
        return theta, math.atan2(ball[1] - y, ball[0] - x)

    theta, facing = heading((-1.5, 0.8))  # to the left: turned right of it, towards the middle
    assert theta == approx(facing - angle) and facing > STANCE_SWITCH
    theta, facing = heading((-1.5, -0.1))  # just right of the middle: the side is kept
    assert -STANCE_SWITCH < facing < 0.0 and theta == approx(facing - angle)
    theta, facing = heading((-1.5, -0.6))  # well to the right: turned over, left of the ball
    assert facing < -STANCE_SWITCH and theta == approx(facing + angle)


def test_the_goalie_faces_the_ball_when_the_stance_angle_is_nought():
    guard = GuardGoal(PARAMS.__class__(goalie_stance_angle=0.0))
    world = WorldModel.build(scene(0.0, GUARD, (-1.5, 0.8), number=1), BallMemory(), PARAMS.ball_lost_time)
    x, y, theta = guard.target(world)
    assert theta == approx(math.atan2(0.8 - y, -1.5 - x)) and abs(y) <= field.GOAL_WIDTH / 2


def test_a_goalie_going_to_a_ball_in_its_zone_goes_home_to_block_when_the_ball_is_shot_at_the_goal():
    """In the bench a goalie that had walked out to a ball lying in its zone let the shot from there pass it."""
    p = planner()
    robot = (GUARD[0] + 0.2, -0.2, -0.5)  # on its way out to the ball
    t, _ = shot(p, 0.0, (-1.8, -0.6), (0.0, 0.0), 10, robot=robot)
    assert p.state.action == "go_to_ball"
    t, _ = shot(p, t, (-1.8, -0.6), (-1.4, 0.5), 8, robot=robot)  # shot at the goal's middle, wide of the goalie
    assert ("go_to_ball", "interrupted", "guard_goal") in causes(p)
    assert p.state.action == "guard_goal"


def test_the_goalie_holds_its_place_closer_than_a_field_player():
    """With the field players' arrival (0.12 m, twice that before moving again) the goalie stood up to 0.2 m off its
    place in the bench when the shot came; it holds goalie_arrive_distance."""
    ball = (0.0, 0.0)  # straight ahead: the place is the middle of the line, facing the field (stance nought)
    p = planner(goalie_stance_angle=0.0)
    _, requests = shot(p, 0.0, ball, (0.0, 0.0), 9, robot=(GUARD[0] - 0.1, 0.0, 0.0))  # 0.1 m behind its place
    assert requests[-1].special_action != "stand" and requests[-1].forward > 0.05
    p = planner(goalie_stance_angle=0.0)
    _, requests = shot(p, 0.0, ball, (0.0, 0.0), 9, robot=(GUARD[0] - 0.03, 0.0, 0.0))  # 3 cm: there
    assert requests[-1].special_action == "stand"


def fed(
    guard: GuardGoal,
    robot: tuple[float, float, float],
    places: list[tuple[float, tuple[float, float]]],
    velocity: tuple[float, float],
) -> object:
    """`guard.crossing` after the ball seen at each (time s, field place) of `places` rolling at `velocity` (m/s,
    field frame), the goalie at `robot`; its last answer."""
    point = None
    for t, place in places:
        world = WorldModel.build(
            scene(t, robot, place, ball_velocity=velocity, number=1), BallMemory(), PARAMS.ball_lost_time
        )
        point = guard.crossing(world)
    return point


def rolled(start: tuple[float, float], velocity: tuple[float, float], frames: int, t0: float = 0.0) -> list:
    """The (time s, field place) of a ball rolling from `start` at `velocity` (m/s) for `frames` frames from t0."""
    return [
        (t0 + i * FRAME, (start[0] + velocity[0] * i * FRAME, start[1] + velocity[1] * i * FRAME))
        for i in range(frames)
    ]


@pytest.mark.parametrize(
    "start, direction",
    [((-1.5, 1.0), (-0.303, -0.953)), ((-1.4, 1.2), (-0.55, -0.83))],  # a cross in front of the area; 0.36 m wide
)
def test_a_ball_passing_near_the_goalie_but_wide_of_the_goal_is_not_blocked(start, direction):
    """The review's cases: the cross drew the goalie out to (-1.88, -0.20), in front of its area; the shot 0.36 m
    wide of the post was blocked."""
    velocity = (1.5 * direction[0], 1.5 * direction[1])
    guard = GuardGoal(PARAMS)
    assert fed(guard, GUARD, rolled(start, velocity, 10), velocity) is None and guard.shot is None
    on_goal = (1.5 * -0.9, 1.5 * -0.6)  # from (-1.0, 1.2): into the goal at y 0.07
    assert fed(GuardGoal(PARAMS), GUARD, rolled((-1.0, 1.2), on_goal, 10), on_goal) is not None


def test_the_block_point_stays_inside_the_penalty_area():
    """A goalie believing itself 0.1 m in front of its area (the area's front line at x -2.05) walks back into it to
    block: the point is BLOCK_X[1] of field x, not level with the goalie."""
    robot = (-1.95, 0.0, 0.0)
    velocity = (-1.5, 0.0)
    point = fed(GuardGoal(PARAMS), robot, rolled((-1.0, 0.3), velocity, 6), velocity)
    assert point is not None and point == (approx(BLOCK_X[1] - robot[0]), approx(0.3))
    assert SHOT_ON_GOAL == approx(field.GOAL_WIDTH / 2 + field.BALL_RADIUS + 0.1)


def test_a_goalie_chasing_a_still_ball_whose_velocity_swings_keeps_chasing_it():
    """My Environment's velocity of a still ball swings up to 0.5 m/s while the robot turns: the goalie's chase was
    interrupted 6 times in 10 s by it (goalie_leaves took it for a shot)."""
    p = planner()
    robot, ball = (GUARD[0] + 0.2, -0.2, -0.5), (-1.8, -0.6)  # on its way out to the ball in its zone
    t, actions = 0.0, []
    for i in range(int(10.0 / FRAME)):
        angle = 2.4 * i  # rad: a direction that swings about, at 0.5 m/s
        p.step(scene(t, robot, ball, ball_velocity=(0.5 * math.cos(angle), 0.5 * math.sin(angle)), number=1))
        actions.append(p.state.action)
        t += FRAME
    assert all(cause != "interrupted" for _, cause, _ in causes(p)), causes(p)
    assert actions[-1] == "go_to_ball" and "guard_goal" not in actions[actions.index("go_to_ball") :]


def test_a_shot_at_a_goalie_turned_from_it_beyond_its_side_is_seen():
    """Turned goalie_stance_angle from the ball and 0.49 rad more by its heading's error, the goalie has a shot
    straight at it come in from behind its side (robot frame x < 0): it still blocks it."""
    guard = GuardGoal(PARAMS)
    start = (-1.3, 0.6)
    world = WorldModel.build(scene(0.0, GUARD, start, number=1), BallMemory(), PARAMS.ball_lost_time)
    x, y, theta = guard.target(world)
    robot = (x, y, theta - 0.49)
    way = math.dist((x, y), start)
    velocity = (1.2 * (x - start[0]) / way, 1.2 * (y - start[1]) / way)
    places = rolled(start, velocity, 15)
    assert fed(guard, robot, places, velocity) is not None
    world = WorldModel.build(scene(places[-1][0], robot, places[-1][1], number=1), BallMemory(), PARAMS.ball_lost_time)
    assert world.ball is not None and world.ball.x < 0.0  # behind its side, in the robot frame


def test_the_shot_track_forgets_places_of_seconds_ago_and_a_block_ends_within_shot_longest():
    """A glimpse of a ball 'rolling at' the goalie (its velocity's noise), then 2 s later a shot straight at it: the
    line is fitted to the shot's places alone (with the old ones it came out slow and askew)."""
    guard = GuardGoal(PARAMS)
    glimpse = [(0.0, (-1.0, 0.6)), (FRAME, (-1.0, 0.6))]
    fed(guard, GUARD, glimpse, (-0.6, -0.3))
    velocity = (-1.5, 0.0)
    places = rolled((-1.2, 0.05), velocity, 5, 2.0)
    assert fed(guard, GUARD, places, velocity) is not None and guard.shot is not None
    assert guard.shot.direction == (approx(-1.0), approx(0.0))
    ahead = places[-1][1][0] - GUARD[0]
    assert guard.shot.until == approx(places[-1][0] + ahead / 1.5 + SHOT_HOLD)
    slow = GuardGoal(PARAMS)  # 0.45 m/s from 2 m out: 4.4 s to the goalie, held SHOT_LONGEST at most
    places = rolled((-0.5, 0.0), (-0.45, 0.0), 12)
    assert fed(slow, GUARD, places, (-0.45, 0.0)) is not None and slow.shot is not None
    assert slow.shot.until == approx(places[-1][0] + SHOT_LONGEST)


def test_a_track_whose_fit_stands_still_is_no_shot():
    """Places that span SHOT_SPAN but fit a speed of nought (to and fro): no shot (was a ZeroDivisionError)."""
    guard = GuardGoal(PARAMS)
    guard.track.extend([(0.0, -1.5, 0.0), (0.125, -1.0, 0.0), (0.25, -1.75, 0.0), (0.375, -1.25, 0.0)])
    world = WorldModel.build(scene(0.375, GUARD, (-1.25, 0.0), number=1), BallMemory(), PARAMS.ball_lost_time)
    guard.aim(world)
    assert guard.shot is None
