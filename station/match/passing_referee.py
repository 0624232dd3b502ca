"""The passing challenge's referee (issue 17): counts passes across the middle band from the world's truth.

RULES-2006.md gives the nearest formal rule (SPL 2009): successive passes across a middle band between the two
lines tangent to the centre circle (player/planner/challenge_band.py), points 1, 2, 3, ... for the first,
second, third successive pass. A pass is counted when the ball, last touched by one robot on one side of the
band, crosses the band to the other side and is next touched by a mate (another robot of the same team). A
crossing is a pass tried; it fails when the ball is next touched by the kicker itself or an opponent, or on the
kicker's side of the band again (it came back), or leaves the field, and a failure ends the run of successive
passes (the next pass scores 1 again). A ball out of the field is put back in front of the robot at home on the
side it went out (the call says where), and so is a ball left lying (station/match/still_ball.py; a tried pass
then fails too). The referee judges from the truth only (touches: station/match/ball_touches.py's chain, on
station/match/referee.py's outline); it never moves a robot.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from player.planner.challenge_band import home, side, side_of
from protocol import field as pitch
from protocol.messages import WorldTruth
from station.match.ball_touches import Point, Touch, TouchChain
from station.match.still_ball import StillBall

RESTART_AHEAD = 0.3  # m: a ball out is put back this far in front of a home spot (towards the band)
OUT_MARGIN = 0.05  # m beyond the side or end line: the ball is out


@dataclass(frozen=True)
class Pass:
    """One pass counted: when it was received (s), by whom from whom, and its points."""

    time: float
    kicker: str  # "red 1"
    receiver: str
    points: int


@dataclass
class PassingTally:
    """What the challenge's summary holds of the passes."""

    passes: list[Pass] = field(default_factory=list)
    tried: int = 0  # crossings of the band after a touch
    failed: dict[str, int] = field(default_factory=dict)  # why a tried pass failed: own touch, opponent, out
    longest_run: int = 0  # successive passes at most

    @property
    def points(self) -> int:
        return sum(p.points for p in self.passes)

    @property
    def completion(self) -> float:
        """Passes counted per pass tried (0 when none was tried)."""
        return len(self.passes) / self.tried if self.tried else 0.0


class PassingReferee:
    """Watches the world frame by frame (`judge`); the tally in `tally`; a ball to put back returned by `judge`."""

    def __init__(self) -> None:
        self.tally = PassingTally()
        self._chain = TouchChain(crossed)  # the last touch, and whether the ball crossed the band since
        self._run = 0  # successive passes so far
        self._still = StillBall()

    def summary(self) -> dict[str, object]:
        """The passes so far, for the challenge's summary."""
        return tally_summary(self.tally)

    def judge(self, truth: WorldTruth) -> tuple[float, float] | None:
        """Judge one frame; where the ball must be put back (m, world frame) if it went out, else None."""
        ball = (truth.ball[0], truth.ball[1])
        if abs(ball[0]) > pitch.FIELD_LENGTH / 2 + OUT_MARGIN or abs(ball[1]) > pitch.FIELD_WIDTH / 2 + OUT_MARGIN:
            return self._put_back("out", ball)
        if self._still.left_lying(truth.time, ball):
            return self._put_back("left lying", ball)
        step = self._chain.step(truth)
        if step.left is not None:
            self.tally.tried += 1
        if step.handover is None:
            return None
        start, end = step.handover
        kicker, toucher = start.robot, end.robot
        if toucher == kicker:
            self._fail("own touch")
        elif side_of(ball[0]) == from_side(start):
            self._fail("came back")  # across and back again: a touch on the kicker's side is no pass
        elif toucher[0] == kicker[0]:
            self._run += 1
            self.tally.longest_run = max(self.tally.longest_run, self._run)
            self.tally.passes.append(Pass(truth.time, _name(kicker), _name(toucher), self._run))
        else:
            self._fail("opponent")
        return None

    def _put_back(self, why: str, ball: tuple[float, float]) -> tuple[float, float]:
        """A tried pass on its way fails (`why`); where the ball goes back: before the home of its side's player."""
        if self._chain.away:
            self._fail(why)
        self._chain.drop()
        number = 1 if ball[0] < 0 else 2
        hx, hy = home(number)
        return hx - side(number) * RESTART_AHEAD, hy

    def _fail(self, why: str) -> None:
        """A tried pass failed (`why`): counted, and the run of successive passes ends."""
        self.tally.failed[why] = self.tally.failed.get(why, 0) + 1
        self._run = 0


def from_side(touch: Touch) -> float:
    """The side of the band a pass starts from: the ball's, or in the band the toucher's (its body's side of the
    middle)."""
    return side_of(touch.ball[0]) or (1.0 if touch.body[0] > 0 else -1.0)


def crossed(touch: Touch, ball: Point) -> bool:
    """Whether the ball lies across the band from where `touch` started it."""
    where = side_of(ball[0])
    return where != 0.0 and where == -from_side(touch)


def _name(robot: tuple[str, int]) -> str:
    return f"{robot[0]} {robot[1]}"


def tally_summary(tally: PassingTally) -> dict[str, object]:
    """The tally as the challenge's summary gives it (JSON-ready)."""
    return {
        "passes": len(tally.passes),
        "points": tally.points,
        "tried": tally.tried,
        "completion": round(tally.completion, 3),
        "longest_run": tally.longest_run,
        "failed": dict(tally.failed),
        "each": [dataclasses.asdict(p) for p in tally.passes],
        "line": f"{len(tally.passes)} passes ({tally.points} points) of {tally.tried} tried",
    }
