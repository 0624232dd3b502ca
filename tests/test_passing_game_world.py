"""Passing in a game, in the shared world with real player processes (issue 17): red field players of the
soccer planner (`--planner soccer`, the default: roles by auction, team messages, passing on) in PLAYING, two
red field players, the ball deep in our half, an opponent standing between it and the goal, the defender free at
its place (on its line, ahead of the ball: a turn of about 35 degrees for the attacker that grabs the ball facing
the goal, within what the hold allows). The attacker passes (it tells the pass in its team message), the mate receives the ball and takes it
on: it touches it and moves it on 0.3 m or more. Judged on the world's truth by the match's pass count (station/match/game_passes.py), with the
sensor model's percepts (`--percepts model`) to keep it short."""

from __future__ import annotations

import math

import pytest

from protocol.messages import WorldTruth
from station.match.ball_touches import Touch
from station.match.challenge import Challenge, ChallengeConfig, Setup
from station.match.game_passes import GamePasses
from station.match.referee import touches

pytestmark = pytest.mark.timeout(600)

BALL = (-1.9, 1.2)  # m, world frame (red attacks +x): deep in our half, beyond the defender's line (x -1.3)
TO_GOAL = math.atan2(-BALL[1], 2.7 - BALL[0])  # rad: the goal attacked at (2.7, 0)
#: 0.55 m from the ball, on our goal line's side of it, facing it: the auction's attacker (the nearest)
ATTACKER = ("red", 2, -2.35, 0.9, math.atan2(BALL[1] - 0.9, BALL[0] + 2.35))
#: the defender's place (its line, half the ball's y), ahead of the ball: about 30 degrees off the line to the goal
DEFENDER = ("red", 3, -1.3, 0.6, math.atan2(BALL[1] - 0.6, BALL[0] + 1.3))
PARKED = ("red", 1, -0.5, -1.9, math.pi / 2)  # red 1 has no player: out of play on the carpet's border
#: no player: it stands 0.55 m up the line from the ball to the goal (0.15 m off it, away from the pass), facing it
IN_THE_WAY = ("blue", 1, -1.33, 1.21, TO_GOAL + math.pi)
TIME = 40.0  # s of simulated time
TAKEN_ON = 0.3  # m the receiver moves the ball on


class PassWatch:
    """A challenge referee that counts passes as a match does, and follows the receiver of the first completed."""

    def __init__(self) -> None:
        self.count = GamePasses()
        self.receiver: Touch | None = None  # the receiving touch of the first pass completed
        self.moved_on = 0.0  # m the receiver moved the ball from where it received it, at most

    def judge(self, truth: WorldTruth) -> None:
        red = self.count.teams["red"]
        before = red.completed
        self.count.judge(truth)
        chain = self.count._chain  # noqa: SLF001  (the touch that completed the pass is the chain's last)
        if self.receiver is None and red.completed > before and chain.last is not None:
            self.receiver = chain.last
        if self.receiver is not None:
            ball = (truth.ball[0], truth.ball[1])
            robot = next(r for r in truth.robots if (r.colour, r.number) == self.receiver.robot)
            last = chain.last.robot if chain.last is not None else None
            if last == self.receiver.robot or touches(robot.pose, ball):
                self.moved_on = max(self.moved_on, math.dist(ball, self.receiver.ball))

    def summary(self) -> dict[str, object]:
        return {"passes": self.count.summary(), "line": f"{self.count.teams['red'].completed} completed"}


def test_an_attacker_blocked_by_an_opponent_passes_and_the_mate_takes_the_ball_on() -> None:
    watch = PassWatch()
    setup = Setup(
        robots=(PARKED, ATTACKER, DEFENDER, IN_THE_WAY),
        ball=BALL,
        players=(2, 3),
        player_options=("--planner", "soccer"),
        world_options=(),
        duration=TIME,
        referee=lambda: watch,
    )
    result = Challenge(ChallengeConfig("passing-game", seed=1, percepts="model"), setup).run(progress=lambda _: None)
    red = watch.count.teams["red"]
    assert result.intents >= 1, f"no pass intent told in {result.duration:.0f} s ({red})"
    assert red.completed >= 1, f"no pass reached a mate: {red}; {result.track[-1]}"
    assert watch.receiver is not None and watch.receiver.robot == ("red", 3)
    assert watch.moved_on >= TAKEN_ON, f"the receiver moved the ball on {watch.moved_on:.2f} m only"
