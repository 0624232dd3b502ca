"""The match's pass count (station/match/game_passes.py) on a staged run: the world's truth frame by frame, the
ball rolled (or dribbled) between robots by hand (test_passing_referee.py's Stage), and the pass intents as the
officials hear them, bad ones refused; and the runner's summary holds the count."""

from __future__ import annotations

import dataclasses
import math

from protocol.gamecontroller import MAX_PLAYERS
from protocol.teammessage import TeamMessage
from station.match.game_passes import GamePasses
from station.match.runner import Match, MatchConfig, MatchResult
from tests.test_passing_referee import FRAME, Stage, chin


def stage_with_count() -> tuple[Stage, GamePasses]:
    count = GamePasses()

    def judge(truth):  # noqa: ANN001, ANN202  (a WorldTruth; the count puts no ball back)
        count.judge(truth)

    stage = Stage(judge)
    stage.robots[("blue", 1)] = (0.8, -1.0, math.pi)
    return stage, count


def announce(count: GamePasses, stage: Stage, number: int, to: int, penalised: bool = False) -> None:
    count.heard("red", TeamMessage(5, number, pass_to=to, penalised=penalised), stage.time)


def dribble(stage: Stage, number: int, to: tuple[float, float], speed: float = 0.2) -> None:
    """Red `number` walks (facing +x, at `speed` m/s) with the ball at its chin until the ball is at `to`."""
    x, y, th = stage.robots[("red", number)]
    a = (x + 0.16 * math.cos(th), y + 0.16 * math.sin(th))
    steps = max(1, int(math.dist(a, to) / (speed * FRAME)))
    for i in range(steps + 1):
        t = i / steps
        ball = (a[0] + t * (to[0] - a[0]), a[1] + t * (to[1] - a[1]))
        stage.robots[("red", number)] = (ball[0] - 0.16 * math.cos(th), ball[1] - 0.16 * math.sin(th), th)
        stage.frame(ball)


def test_an_announced_pass_to_a_mate_is_tried_and_completed_and_to_the_mate_aimed_at() -> None:
    stage, count = stage_with_count()
    announce(count, stage, 1, 2)
    stage.roll(chin(1), chin(2))
    red = count.teams["red"]
    assert (red.announced, red.announced_completed, red.to_aimed, red.unannounced_completed) == (1, 1, 1, 0)
    assert count.teams["blue"].announced == 0


def test_an_unannounced_kick_to_a_mate_is_counted_apart_and_a_dribble_is_no_pass() -> None:
    """Issue 17's figure is the announced passes: a ball that reaches a mate unannounced (a team that never passes
    has such touches) is counted apart, outside the passes tried and the completion."""
    stage, count = stage_with_count()
    stage.roll(chin(1), chin(3))  # 0.8 m to a mate, no intent told
    red = count.teams["red"]
    assert (red.announced, red.announced_completed, red.unannounced_completed) == (0, 0, 1)
    assert count.summary()["red"]["completion"] == 0.0
    stage.roll(chin(3), (0.66, -1.0))  # to the opponent, unannounced: a loss, not a pass tried
    assert (red.announced, red.unannounced_completed) == (0, 1) and not red.failed
    dribble(stage, 3, (0.3, 0.0))  # 1.1 m with the ball at its chin ...
    stage.roll((0.3, 0.0), chin(2))  # ... then 0.34 m on to a mate: the ball never left a touch by PASS_DISTANCE
    assert (red.announced, red.unannounced_completed) == (0, 1), "a dribble to a mate is no pass"
    announce(count, stage, 2, 3)
    stage.robots[("red", 3)] = (-0.8, -0.5, 0.0)
    stage.roll(chin(2), chin(3))  # announced: a pass tried and completed
    assert (red.announced, red.announced_completed, red.unannounced_completed) == (1, 1, 1)
    assert count.summary()["red"]["completion"] == 1.0


def test_the_officials_refuse_intents_no_robot_may_announce_and_keep_no_more_than_the_players() -> None:
    """A penalised robot, a pass to itself or to a number beyond MAX_PLAYERS, a sender's number out of range: each
    refused by why, none makes the next kick an announced pass, and a flood of numbers keeps no memory of them."""
    stage, count = stage_with_count()
    announce(count, stage, 1, 2, penalised=True)
    announce(count, stage, 1, 1)
    announce(count, stage, 1, MAX_PLAYERS + 1)
    for number in (0, -3, MAX_PLAYERS + 1, *range(1000, 2000)):
        announce(count, stage, number, 2)
    red = count.teams["red"]
    assert red.refused == {"penalised": 1, "to_itself": 1, "out_of_range": 1, "bad_number": 1003}
    assert len(count._intents) <= 2 * MAX_PLAYERS, "bad numbers are not kept"
    stage.roll(chin(1), chin(2))
    assert (red.announced, red.unannounced_completed) == (0, 1), "the refused intent announced nothing"
    assert count.summary()["red"]["refused"] == red.refused


def test_an_announced_pass_to_an_opponent_or_put_back_fails_and_says_why() -> None:
    stage, count = stage_with_count()
    announce(count, stage, 3, 2)
    stage.roll(chin(3), (0.66, -1.0))  # intercepted by blue 1
    red = count.teams["red"]
    assert (red.announced, red.announced_completed) == (1, 0) and red.failed == {"opponent": 1}
    announce(count, stage, 1, 2)
    stage.roll(chin(1), (0.4, 0.9))  # on its way, then the ball goes out
    count.drop("ball_out")
    assert red.announced == 2 and red.failed == {"opponent": 1, "ball_out": 1}
    stage.robots[("red", 1)] = (0.0, 1.5, 0.0)  # an intent heard long ago is over (PASS_HEARD)
    stage.time += 10.0
    stage.roll(chin(1), (2.0, 1.5))
    assert red.announced == 2


def test_the_match_summary_holds_the_passes_by_team() -> None:
    stage, count = stage_with_count()
    announce(count, stage, 1, 2)
    stage.roll(chin(1), chin(2))
    result = MatchResult(score={"red": 0, "blue": 0}, passes=count.summary())
    written = dataclasses.asdict(result)["passes"]
    assert written["red"]["announced"] == 1 and written["red"]["completion"] == 1.0
    assert written["blue"] == {**written["blue"], "announced": 0, "announced_completed": 0, "completion": 0.0}


def test_the_officials_ear_keeps_no_more_than_the_players_under_a_flood_of_numbers() -> None:
    """The runner's ear (Match._heard_message, as the TeamEar calls it): messages from 1000 made-up player numbers
    are counted (messages, the pass count's refusals) but kept by no map keyed by number (roles, the feed's
    radios)."""
    match = Match(MatchConfig())
    for number in (3, *range(1000, 2000)):
        match._heard_message("red", 60, TeamMessage(5, number, role="attacker"))  # noqa: SLF001  (the ear's call)
    assert match._messages["red"] == 1001  # noqa: SLF001
    assert match.passes.teams["red"].refused == {"bad_number": 1000}
    assert list(match._roles) == [("red", 3)]  # noqa: SLF001
    assert list(match.feed._radios) == [("red", 3)]  # noqa: SLF001
