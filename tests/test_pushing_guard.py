"""The pushing guard (player/planner/pushing.py, issue 15) through the whole planner, with staged inputs: a contact
whose sighting flickers still ends in a back-off before the referee's 3 s, and the goalie is guarded outside its
penalty area (the referee calls goalie pushing there), not inside it; with the ball at the chin the back-off does not
turn. No simulator: the scenes are what My
Environment would remember (tests/test_matchplay.py's helpers)."""

from __future__ import annotations

from player.planner.pushing import PushGuard
from player.planner.world_model import SeenRobot
from protocol.messages import MotionRequest
from tests.test_matchplay import PUSHING_TIME, planner, scene
from tests.test_planner import FRAME, PARAMS

OPPONENT = (0.22, 0.05, "blue")  # m, robot frame at the origin facing +x: in contact, ahead, a little left
BALL = (0.6, 0.05)  # m: beyond it, so that the role walks on into it


def back_off_time(robot: tuple[float, float, float], seen: object, number: int = 2, seconds: float = 3.5) -> float:
    """s from the first contact to the guard's first back-off (inf: none in `seconds`); `seen(t)`: whether the
    opponent (OPPONENT, moved with the robot) is seen at t."""
    p = planner()
    x, y, _ = robot
    other = (x + OPPONENT[0], y + OPPONENT[1], OPPONENT[2])
    ball = (x + BALL[0], y + BALL[1])
    for i in range(round(seconds / FRAME)):
        t = i * FRAME
        p.step(scene(t, robot, ball, (other,) if seen(t) else (), number=number))  # type: ignore[operator]
        if p.push_guard.back_offs:
            return t
    return float("inf")


def test_a_contact_seen_on_and_off_still_ends_in_a_back_off_before_the_call():
    """Seen 0.4 s, unseen 0.3 s, over and over (the head on the ball, the robot in and out of view): the referee's
    clock runs on the truth. Forgotten at each gap, the guard never backed off."""
    t = back_off_time((0.0, 0.0, 0.0), lambda t: t % 0.7 < 0.4)
    assert t <= PARAMS.push_back_off_after + 0.1, f"backed off at {t:.2f} s"
    assert t < PUSHING_TIME - 1.0, "with a second left for the back-off to break the contact"


def test_a_contact_that_ended_is_forgotten():
    """Seen 0.5 s, then not for longer than push_contact_gap, then again: the clock starts afresh."""
    gap = PARAMS.push_contact_gap + 0.2
    t = back_off_time((0.0, 0.0, 0.0), lambda t: t < 0.5 or t > 0.5 + gap)
    assert t >= 0.5 + gap + PARAMS.push_back_off_after - 0.1


def test_the_goalie_outside_its_area_backs_off_but_not_inside_it():
    """Outside its own penalty area the goalie is called for pushing like anyone; it used to be left unguarded."""
    outside = back_off_time((-1.0, 0.0, 0.0), lambda t: True, number=1)
    assert outside < PUSHING_TIME - 1.0, f"outside its area: {outside}"
    inside = back_off_time((-2.5, 0.0, 0.0), lambda t: True, number=1)
    assert inside == float("inf"), "inside its area the referee does not call it: it holds its ground"


def test_holding_the_ball_the_back_off_walks_straight_back():
    """A turn sweeps a ball at the chin along: in matches a robot backing off turning while it let go of the ball
    held it past the referee's 3 s. Without the ball it turns away from the robot pushed."""
    guard = PushGuard(PARAMS)
    ahead = (SeenRobot(OPPONENT[0], OPPONENT[1], OPPONENT[2], False, 0.0, 0.9),)
    walk = MotionRequest(0.1, 0.0, 0.0)
    turns = {}
    for holding in (False, True):
        guard.reset()
        for i in range(round((PARAMS.push_back_off_after + 0.2) / FRAME)):
            request = guard.step(i * FRAME, ahead, walk, holding)
        turns[holding] = request.turn
        assert request.forward < 0, "backing off"
    assert turns[False] < 0 and turns[True] == 0.0, turns
