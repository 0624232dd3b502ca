"""Passing in a game, in the shared world with real player processes (issue 17): two red field players of the
soccer planner (`--planner soccer`, the default: roles by auction, team messages, passing on) in PLAYING, an
opponent standing between the ball and the goal, the mate free ahead and to the side, facing the ball (a turn of
about 35 degrees for the attacker that grabs the ball facing the goal, within what the hold allows). The attacker
passes (it tells the pass in its team message), the mate receives the ball and takes it on: it touches it and
moves it on 0.3 m or more. Judged on the world's truth by the match's pass count (station/match/game_passes.py),
with the sensor model's percepts (`--percepts model`) to keep it short.

The roles' own places are all behind the ball, so the mate is held where it stands by the world (its player runs,
and believes it stands) until the ball moves; localization, which starts knowing nothing, settles while both are
held for the first SETTLE s (it settled wrongly, mirrored, near the corners and deep in our half, where this was
first staged)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import pytest

from protocol.messages import WorldTruth
from protocol.teammessage import TeamMessage
from station.match.ball_touches import Touch
from station.match.challenge import Challenge, ChallengeConfig, Setup
from station.match.game_passes import GamePasses
from station.match.referee import touches

pytestmark = pytest.mark.timeout(600)

BALL = (0.45, 0.0)  # m, world frame (red attacks +x)
ATTACKER = ("red", 2, -0.1, 0.0, 0.0)  # behind the ball, facing the goal, nearer it than the receiver (attacker)
#: ahead and to the left of the ball, facing it (35 degrees off the line to the goal), held there until the ball moves
RECEIVER = ("red", 3, 1.6, 0.8, math.atan2(-0.8, 0.45 - 1.6))
PARKED = ("red", 1, -0.5, -1.9, math.pi / 2)  # red 1 has no player: out of play on the carpet's border
#: no player: it stands between the ball and the goal (0.12 m off the line to the goal's centre), facing the ball,
#: 0.55 m off the pass's line: the kick's spread (10 degrees median, up to 27 from an unfinished set-up, in this
#: staging's runs) sent a pass 0.46 m clear of it into its flank
IN_THE_WAY = ("blue", 1, 1.25, -0.12, math.pi)
MOVED = 0.5  # m: the ball this far from its start has been kicked (or pushed): the receiver is let go
SETTLE = 8.0  # s both red robots are held standing at first (the world's hold): localization settles meanwhile
TIME = 45.0  # s of simulated time
TAKEN_ON = 0.3  # m the receiver moves the ball on


class HeldChallenge(Challenge):
    """The challenge runner, with the players' robots held standing once the world runs (released by the referee),
    and the team messages it hears handed on (`hear`: to the pass count, which judges announced passes by them)."""

    hear: Callable[[str, TeamMessage], None] = staticmethod(lambda colour, message: None)

    def _heard(self, colour: str, size: int, message: TeamMessage | None) -> None:
        super()._heard(colour, size, message)
        if message is not None:
            self.hear(colour, message)

    def _start(self, folder: Path, stack, progress) -> None:  # noqa: ANN001  (as Challenge._start)
        super()._start(folder, stack, progress)
        assert self.link is not None
        for number in self.setup.players:
            self.link.command("hold", {"colour": "red", "number": number, "mode": "stand"}, timeout=5.0)

    def release(self, number: int) -> None:
        """Let red `number` go."""
        assert self.link is not None
        self.link.command("release", {"colour": "red", "number": number}, timeout=5.0)


class PassWatch:
    """A challenge referee that counts passes as a match does, and follows the receiver of the first completed."""

    def __init__(self) -> None:
        self.release: Callable[[int], None] = lambda number: None  # let a robot held go (HeldChallenge.release)
        self.held = {ATTACKER[1], RECEIVER[1]}
        self.count = GamePasses()
        self.receiver: Touch | None = None  # the receiving touch of the first pass completed
        self.moved_on = 0.0  # m the receiver moved the ball from where it received it, at most
        self.now = 0.0  # s, the time of the last frame judged (a message heard is counted at it)

    def heard(self, colour: str, message: TeamMessage) -> None:
        """A team message heard (the challenge's ear thread): to the pass count."""
        self.count.heard(colour, message, self.now)

    def judge(self, truth: WorldTruth) -> None:
        self.now = truth.time
        ball = (truth.ball[0], truth.ball[1])
        for number, due in ((ATTACKER[1], truth.time >= SETTLE), (RECEIVER[1], math.dist(ball, BALL) >= MOVED)):
            if number in self.held and due:
                self.held.discard(number)
                self.release(number)
        red = self.count.teams["red"]
        before = red.announced_completed
        self.count.judge(truth)
        chain = self.count._chain  # noqa: SLF001  (the touch that completed the pass is the chain's last)
        if self.receiver is None and red.announced_completed > before and chain.last is not None:
            self.receiver = chain.last
        if self.receiver is not None:
            robot = next(r for r in truth.robots if (r.colour, r.number) == self.receiver.robot)
            last = chain.last.robot if chain.last is not None else None
            if last == self.receiver.robot or touches(robot.pose, ball):
                self.moved_on = max(self.moved_on, math.dist(ball, self.receiver.ball))

    def summary(self) -> dict[str, object]:
        return {"passes": self.count.summary(), "line": f"{self.count.teams['red'].announced_completed} completed"}


def test_an_attacker_blocked_by_an_opponent_passes_and_the_mate_takes_the_ball_on() -> None:
    watch = PassWatch()
    setup = Setup(
        robots=(PARKED, ATTACKER, RECEIVER, IN_THE_WAY),
        ball=BALL,
        players=(2, 3),
        player_options=("--planner", "soccer"),
        world_options=(),
        duration=TIME,
        referee=lambda: watch,
    )
    challenge = HeldChallenge(ChallengeConfig("passing-game", seed=2, percepts="model"), setup)
    watch.release = challenge.release
    challenge.hear = watch.heard
    result = challenge.run(progress=lambda _: None)
    red = watch.count.teams["red"]
    assert result.intents >= 1, f"no pass intent told in {result.duration:.0f} s ({red})"
    assert red.announced_completed >= 1, f"no announced pass reached a mate: {red}; {result.track[-1]}"
    assert watch.receiver is not None and watch.receiver.robot == ("red", 3)
    assert watch.moved_on >= TAKEN_ON, f"the receiver moved the ball on {watch.moved_on:.2f} m only"
