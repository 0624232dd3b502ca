"""The goalie's guard and block (issue 15; actions/positioning.py's GuardGoal, roles/table_role.py's GOALIE) on staged
scenes: synthetic inputs as My Environment and the localization would give them (tests/test_planner.py's `scene`),
no simulator. The bench (tests/bench/planner.py --only goalie) measures the saves."""

from __future__ import annotations

import math

import pytest

from player.planner.actions.positioning import STANCE_SWITCH, GuardGoal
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
