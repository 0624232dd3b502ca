"""The passing challenge's referee (station/match/passing_referee.py) on a staged run: the world's truth frame by
frame, as the world's station link sends it, with the ball rolled between robots by hand."""

from __future__ import annotations

import math
from collections.abc import Callable

from protocol.messages import Pose2D, RobotTruth, WorldTruth
from station.match.passing_referee import PassingReferee

ROBOTS = {("red", 1): (-0.8, 0.3, 0.0), ("red", 2): (0.8, 0.0, math.pi), ("red", 3): (-0.8, -0.5, 0.0)}
FRAME = 1 / 30  # s


class Stage:
    """Feeds the referee the frames of a ball rolled in straight lines; robots stand where they are put. `judge`:
    another referee's (the match's pass count, test_passing_match_count.py), instead of the challenge's."""

    def __init__(self, judge: Callable[[WorldTruth], tuple[float, float] | None] | None = None) -> None:
        self.referee = PassingReferee()
        self.judge = judge if judge is not None else self.referee.judge
        self.time = 0.0
        self.robots = dict(ROBOTS)
        self.calls: list[tuple[float, float]] = []

    def roll(self, a: tuple[float, float], b: tuple[float, float], speed: float = 1.0) -> None:
        steps = max(1, int(math.dist(a, b) / (speed * FRAME)))
        for i in range(steps + 1):
            t = i / steps
            self.frame((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))

    def frame(self, ball: tuple[float, float]) -> None:
        robots = tuple(
            RobotTruth(c, n, Pose2D(x, y, th), 0.1, 0.0, 0.0, False) for (c, n), (x, y, th) in self.robots.items()
        )
        call = self.judge(WorldTruth(self.time, int(self.time * 30), robots, (*ball, 0.04), (0.0, 0.0, 0.0)))
        if call is not None:
            self.calls.append(call)
        self.time += FRAME


def chin(number: int) -> tuple[float, float]:
    x, y, th = ROBOTS[("red", number)]
    return x + 0.16 * math.cos(th), y + 0.16 * math.sin(th)


def test_successive_passes_across_the_band_score_one_two_three() -> None:
    stage = Stage()
    stage.roll(chin(1), chin(2))
    stage.roll(chin(2), chin(3))
    stage.roll(chin(3), chin(2))
    tally = stage.referee.tally
    assert [(p.kicker, p.receiver, p.points) for p in tally.passes] == [
        ("red 1", "red 2", 1),
        ("red 2", "red 3", 2),
        ("red 3", "red 2", 3),
    ]
    assert tally.points == 6 and tally.tried == 3 and tally.completion == 1.0 and tally.longest_run == 3
    assert all(0 < p.time < stage.time for p in tally.passes)


def test_a_pass_that_does_not_cross_the_band_or_reaches_no_mate_is_not_counted() -> None:
    stage = Stage()
    stage.roll(chin(1), chin(3))  # to a mate on the same side: no crossing, no pass tried
    assert stage.referee.tally.tried == 0 and not stage.referee.tally.passes
    stage.robots[("blue", 1)] = (0.8, -1.0, math.pi)
    stage.roll(chin(3), (0.66, -1.0))  # across, to an opponent
    assert stage.referee.tally.failed == {"opponent": 1} and not stage.referee.tally.passes
    stage.roll((0.66, -1.0), (2.8, -1.0))  # the opponent's kick goes out over the end line: back in play
    assert stage.calls and stage.calls[0][0] > 0, "put back on the side it went out"
    stage.roll(chin(2), chin(1))  # a pass again: one point, the run began anew
    assert [p.points for p in stage.referee.tally.passes] == [1]
    assert stage.referee.tally.tried == 2 and stage.referee.tally.completion == 0.5


def test_a_ball_that_crosses_and_rolls_back_to_the_kicker_is_a_failed_pass() -> None:
    stage = Stage()
    stage.roll(chin(1), (0.4, 0.3))
    stage.roll((0.4, 0.3), chin(1))
    assert stage.referee.tally.failed == {"own touch": 1} and stage.referee.tally.tried == 1


def test_a_ball_left_lying_is_put_back_before_a_player_and_a_pass_on_its_way_fails() -> None:
    stage = Stage()
    stage.roll(chin(1), (0.5, 0.9))  # across the band, between the robots: nobody takes it
    for _ in range(int(21.0 / FRAME)):
        stage.frame((0.5, 0.9))
    assert stage.calls == [(0.55, 0.0)], "in front of player 2's spot, the side it lay on"
    assert stage.referee.tally.failed == {"left lying": 1}


def test_a_ball_that_comes_back_across_the_band_to_the_kickers_side_is_no_pass_to_a_mate_there() -> None:
    stage = Stage()
    stage.roll(chin(1), (0.4, 0.0))
    stage.roll((0.4, 0.0), chin(3))  # back across, to player 3 on the kicker's side
    assert not stage.referee.tally.passes and stage.referee.tally.failed == {"came back": 1}
