"""The match referee's calls, each on a staged position of the world's truth (WorldTruth, as the world sends it)."""

from __future__ import annotations

import math

import pytest

from protocol import field
from protocol.messages import Pose2D, RobotTruth, WorldTruth
from station.match import rules
from station.match.game_controller import GameController, GameSettings
from station.match.referee import MatchReferee, RefereeCall, defended_goal, in_own_penalty_area
from station.match.rules import Call

HALF_X = field.FIELD_LENGTH / 2


def robot(colour: str, number: int, x: float, y: float, theta: float = 0.0, fallen: bool = False) -> RobotTruth:
    return RobotTruth(colour, number, Pose2D(x, y, theta), 0.1, 0.0, 0.0, fallen)


def truth(t: float, robots: list[RobotTruth], ball: tuple[float, float] = (0.5, 0.5)) -> WorldTruth:
    return WorldTruth(t, round(t * 30), tuple(robots), (ball[0], ball[1], field.BALL_RADIUS), (0.0, 0.0, 0.0))


def game_playing() -> GameController:
    gc = GameController(GameSettings(half=600.0, ready_time=1.0, set_time=1.0))
    gc.start(0.0)
    gc.update(1.0)
    gc.update(2.0)
    assert gc.state == "PLAYING"
    return gc


def run(referee: MatchReferee, gc: GameController, frames: list[WorldTruth]) -> list[RefereeCall]:
    calls: list[RefereeCall] = []
    for frame in frames:
        gc.update(frame.time)
        calls += referee.judge(frame, gc)
    return calls


def seconds(start: float, end: float, step: float = 0.1) -> list[float]:
    return [start + k * step for k in range(round((end - start) / step) + 1)]


def test_the_ends_change_at_half_time() -> None:
    assert defended_goal("red", True) == field.YELLOW and defended_goal("blue", True) == field.SKYBLUE
    assert defended_goal("red", False) == field.SKYBLUE
    assert in_own_penalty_area(-HALF_X + 0.3, 0.2, "red", True)
    assert not in_own_penalty_area(-HALF_X + 0.3, 0.2, "red", False)
    assert in_own_penalty_area(HALF_X - 0.3, -0.6, "blue", True)


def test_a_ball_in_the_yellow_goal_is_blues_goal_and_counts() -> None:
    gc, referee = game_playing(), MatchReferee()
    far = [robot("red", 2, 1.0, 1.0), robot("blue", 2, -1.0, -1.0)]
    # The kick-off is over once the ball is touched outside the centre circle.
    calls = run(referee, gc, [truth(t, far + [robot("blue", 3, -0.5, 0.0)], (-0.37, 0.0)) for t in (2.1, 2.2)])
    calls += run(referee, gc, [truth(2.3, far, (-HALF_X - 0.1, 0.1))])
    assert [c.kind for c in calls] == ["goal"]
    assert calls[0].colour == "blue" and "yellow" in calls[0].reason


def test_a_kick_off_shot_may_not_score() -> None:
    gc, referee = game_playing(), MatchReferee()
    kicker = robot("red", 2, -0.2, 0.0)  # red kicks off, touching the ball in the centre circle
    calls = run(referee, gc, [truth(t, [kicker], (-0.05, 0.0)) for t in (2.1, 2.2)])
    calls += run(referee, gc, [truth(2.5, [], (HALF_X + 0.1, 0.0))])  # straight into the sky-blue goal
    assert [c.kind for c in calls] == ["kick_off_goal"]
    assert calls[0].ball is not None and abs(calls[0].ball[1]) < field.FIELD_WIDTH / 2


def test_the_ball_out_is_thrown_in_behind_the_robot_that_touched_it_last() -> None:
    gc, referee = game_playing(), MatchReferee()
    toucher = robot("blue", 3, 0.5, 1.6, math.pi / 2)  # blue defends the sky-blue goal (+x) in the first half
    calls = run(referee, gc, [truth(2.1, [toucher], (0.5, 1.72))])
    calls += run(referee, gc, [truth(t, [], (0.5, 1.9)) for t in seconds(2.2, 3.4)])
    assert [c.kind for c in calls] == ["ball_out"]
    x, y = calls[0].ball
    assert y == pytest.approx(field.FIELD_WIDTH / 2 - 0.4) and x == pytest.approx(1.5)  # 1 m towards +x


def test_holding_the_ball_over_3_s_is_penalised() -> None:
    gc, referee = game_playing(), MatchReferee()
    holder = robot("red", 3, 0.0, 0.8)
    calls = run(referee, gc, [truth(t, [holder], (0.14, 0.8)) for t in seconds(3.0, 6.0)])
    assert calls == []  # 3.0 s held: not yet
    calls = run(referee, gc, [truth(6.2, [holder], (0.14, 0.8))])
    assert [(c.kind, c.call, c.colour, c.number) for c in calls] == [("penalty", Call.BALL_HOLDING, "red", 3)]


def test_the_goalie_may_hold_5_s_in_its_own_area() -> None:
    gc, referee = game_playing(), MatchReferee()
    goalie = robot("red", 1, -HALF_X + 0.3, 0.0)
    ball = (-HALF_X + 0.44, 0.0)
    assert run(referee, gc, [truth(t, [goalie], ball) for t in seconds(3.0, 7.9)]) == []
    calls = run(referee, gc, [truth(8.2, [goalie], ball)])
    assert [c.call for c in calls] == [Call.BALL_HOLDING]


def test_a_field_player_with_both_front_legs_in_its_own_area_is_an_illegal_defender() -> None:
    gc, referee = game_playing(), MatchReferee()
    half_in = robot("red", 2, -HALF_X + 0.65 + 0.05, 0.0, math.pi)  # facing its goal, shoulders in the area
    calls = run(referee, gc, [truth(3.0, [half_in])])
    assert [c.call for c in calls] == [Call.ILLEGAL_DEFENDER]
    gc2, referee2 = game_playing(), MatchReferee()
    backwards = robot("red", 2, -HALF_X + 0.65 + 0.02, 0.0, 0.0)  # rump in, front legs out: legal
    assert run(referee2, gc2, [truth(3.0, [backwards])]) == []
    goalie = robot("red", 1, -HALF_X + 0.3, 0.0)
    assert run(referee2, gc2, [truth(3.1, [goalie])]) == []


def test_pushing_an_opponent_over_3_s_is_penalised_the_pushed_is_not() -> None:
    gc, referee = game_playing(), MatchReferee()
    pusher, pushed = robot("blue", 3, 0.0, 0.0, 0.0), robot("red", 4, 0.2, 0.0, 0.0)  # red faces away
    assert run(referee, gc, [truth(t, [pusher, pushed], (1.0, 1.0)) for t in seconds(3.0, 6.0)]) == []
    calls = run(referee, gc, [truth(6.2, [pusher, pushed], (1.0, 1.0))])
    assert [(c.call, c.colour, c.number) for c in calls] == [(Call.PLAYER_PUSHING, "blue", 3)]


def test_leaving_the_field_and_a_fall_not_up_in_10_s() -> None:
    gc, referee = game_playing(), MatchReferee()
    gone = robot("red", 2, 0.0, field.CARPET_WIDTH / 2 + 0.05)
    calls = run(referee, gc, [truth(3.0, [gone])])
    assert [c.call for c in calls] == [Call.LEAVING_THE_FIELD]
    down = robot("blue", 2, 1.0, 0.0, fallen=True)
    assert run(referee, gc, [truth(t, [down]) for t in seconds(4.0, 4.0 + rules.FALLEN_TIME)]) == []
    calls = run(referee, gc, [truth(4.2 + rules.FALLEN_TIME, [down])])
    assert [c.call for c in calls] == [Call.REQUEST_FOR_PICKUP]
    up_again = robot("blue", 3, 1.0, 0.0, fallen=True)  # fallen 9 s, up, fallen again: the clock restarts
    frames = [truth(t, [up_again]) for t in seconds(20.0, 29.0)]
    frames += [truth(29.1, [robot("blue", 3, 1.0, 0.0)])]
    frames += [truth(t, [up_again]) for t in seconds(29.2, 38.0)]
    assert [c for c in run(referee, gc, frames) if c.kind == "penalty"] == []


def test_a_penalised_robot_is_not_judged() -> None:
    gc, referee = game_playing(), MatchReferee()
    gc.penalise("red", 2, Call.MANUAL, 2.5, "test")
    gone = robot("red", 2, 0.0, field.CARPET_WIDTH / 2 + 0.3)  # off the field, as the penalty put it
    assert run(referee, gc, [truth(3.0, [gone])]) == []


def test_a_stuck_game_puts_the_ball_back_on_the_centre_spot() -> None:
    gc, referee = game_playing(), MatchReferee()
    frames = [
        truth(t, [robot("red", 2, -1.0, 0.0)], (1.0, 1.0)) for t in seconds(2.0, 2.0 + rules.GAME_STUCK_TIME, 0.5)
    ]
    assert run(referee, gc, frames) == []
    calls = run(referee, gc, [truth(2.6 + rules.GAME_STUCK_TIME, [], (1.0, 1.0))])
    assert [(c.kind, c.ball) for c in calls] == [("game_stuck", (0.0, 0.0))]


def test_outside_playing_only_the_robots_are_judged() -> None:
    gc, referee = GameController(), MatchReferee()
    gc.start(0.0)  # READY
    frames = [truth(1.0, [robot("red", 2, 0.0, 0.0)], (-HALF_X - 0.1, 0.0))]
    assert run(referee, gc, frames) == []  # a ball in a goal in READY is no goal
    calls = run(referee, gc, [truth(2.0, [robot("red", 2, 0.0, field.CARPET_WIDTH)])])
    assert [c.call for c in calls] == [Call.LEAVING_THE_FIELD]


def test_at_set_the_referee_calls_each_robot_not_legally_placed_and_no_other() -> None:
    gc = GameController(GameSettings(ready_time=1.0))
    gc.start(0.0)
    gc.update(1.0)
    assert gc.state == "SET" and gc.kicking == "red" and gc.first_half  # red defends -x, blue +x
    gc.penalise("blue", 4, Call.PLAYER_PUSHING, 1.0, "staged")
    robots = [
        robot("red", 1, -2.5, 0.0),  # legal: in its goal
        robot("red", 2, -0.1, 0.0),  # legal: the kicker, in the centre circle
        robot("red", 3, 0.5, 0.4),  # in the opponents' half
        robot("red", 4, 0.6, 0.0),  # there too, but placed this frame: skipped
        robot("blue", 1, 0.1, 0.05),  # in the centre circle, and red kicks off
        robot("blue", 2, 1.0, field.FIELD_WIDTH / 2 + 0.2),  # off the field
        robot("blue", 3, 1.0, -0.5),  # legal
        robot("blue", 4, -1.0, 0.0),  # penalised: not judged
    ]
    calls = MatchReferee().judge_kick_off(truth(5.0, robots), gc, skip={("red", 4)})
    assert [(c.kind, c.colour, c.number) for c in calls] == [
        ("placed", "red", 3),
        ("placed", "blue", 1),
        ("placed", "blue", 2),
    ]
    reasons = [c.reason for c in calls]
    assert reasons[0].startswith("in the opponents' half") and "centre circle" in reasons[1], reasons
    assert reasons[2].startswith("off the field"), reasons
    assert calls[0].evidence == {"robot": (0.5, 0.4, 0.0)} and calls[0].time == 5.0
    # After half time (red defends +x, blue -x) with blue kicking off: red's two in red's old half are called, blue
    # 1 in the centre circle on its own side is not.
    second = GameController(GameSettings(ready_time=1.0, first_kick_off="blue"))
    second.start(0.0)
    second.first_half = False
    second.update(1.0)
    robots = [robot("red", 1, -2.5, 0.0), robot("red", 2, -0.1, 0.0), robot("blue", 1, -0.1, 0.05)]
    calls = MatchReferee().judge_kick_off(truth(5.0, robots), second)
    assert [(c.colour, c.number) for c in calls] == [("red", 1), ("red", 2)]
