"""The match's pass count (station/match/game_passes.py) on a staged run: the world's truth frame by frame, the
ball rolled between robots by hand (test_passing_referee.py's Stage), and the pass intents as the officials hear
them; and the runner's summary holds the count."""

from __future__ import annotations

import dataclasses
import math

from protocol.teammessage import TeamMessage
from station.match.game_passes import GamePasses
from station.match.runner import TEAM_KINDS, MatchResult
from tests.test_passing_referee import Stage, chin


def stage_with_count() -> tuple[Stage, GamePasses]:
    count = GamePasses()

    def judge(truth):  # noqa: ANN001, ANN202  (a WorldTruth; the count puts no ball back)
        count.judge(truth)

    stage = Stage(judge)
    stage.robots[("blue", 1)] = (0.8, -1.0, math.pi)
    return stage, count


def announce(count: GamePasses, stage: Stage, number: int, to: int) -> None:
    count.heard("red", TeamMessage(5, number, pass_to=to), stage.time)


def test_an_announced_pass_to_a_mate_is_tried_and_completed_and_to_the_mate_aimed_at() -> None:
    stage, count = stage_with_count()
    announce(count, stage, 1, 2)
    stage.roll(chin(1), chin(2))
    red = count.teams["red"]
    assert (red.tried, red.completed, red.announced, red.announced_completed, red.to_aimed) == (1, 1, 1, 1, 1)
    assert count.teams["blue"].tried == 0


def test_an_unannounced_kick_is_a_pass_only_when_a_mate_takes_it_and_a_dribble_is_none() -> None:
    stage, count = stage_with_count()
    stage.roll(chin(1), chin(3))  # 0.8 m to a mate, no intent told: a pass all the same
    red = count.teams["red"]
    assert (red.tried, red.completed, red.announced) == (1, 1, 0)
    stage.roll(chin(3), (0.66, -1.0))  # to the opponent, unannounced: a loss, not a pass tried
    assert (red.tried, red.completed) == (1, 1) and not red.failed
    x, y = chin(3)
    stage.roll(chin(3), (x + 0.3, y))  # rolled 0.3 m and touched again by ... nobody: no pass either
    assert red.tried == 1


def test_an_announced_pass_to_an_opponent_or_put_back_fails_and_says_why() -> None:
    stage, count = stage_with_count()
    announce(count, stage, 3, 2)
    stage.roll(chin(3), (0.66, -1.0))  # intercepted by blue 1
    red = count.teams["red"]
    assert (red.tried, red.completed, red.announced) == (1, 0, 1) and red.failed == {"opponent": 1}
    announce(count, stage, 1, 2)
    stage.roll(chin(1), (0.4, 0.9))  # on its way, then the ball goes out
    count.drop("ball_out")
    assert red.tried == 2 and red.failed == {"opponent": 1, "ball_out": 1}
    stage.robots[("red", 1)] = (0.0, 1.5, 0.0)  # an intent heard long ago is over (PASS_HEARD)
    stage.time += 10.0
    stage.roll(chin(1), (2.0, 1.5))
    assert red.tried == 2


def test_the_match_summary_holds_the_passes_by_team_and_a_team_plays_with_passing_off() -> None:
    stage, count = stage_with_count()
    announce(count, stage, 1, 2)
    stage.roll(chin(1), chin(2))
    result = MatchResult(score={"red": 0, "blue": 0}, passes=count.summary())
    written = dataclasses.asdict(result)["passes"]
    assert written["red"]["tried"] == 1 and written["red"]["completion"] == 1.0
    assert written["blue"] == {**written["blue"], "tried": 0, "completed": 0, "completion": 0.0}
    assert TEAM_KINDS["cerberus-nopass"] == ("--passing", "off")
