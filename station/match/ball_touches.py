"""The ball from touch to touch (issue 17): who touched it last, when it left that touch, and who touched it next.

One piece for both passing referees, the challenge's (passing_referee.py: a pass crosses the middle band) and the
match's (game_passes.py: a pass leaves the kicker and reaches a mate). Each world frame the robot whose outline
the ball touches (referee.py's `touches`; the first of several) is the last toucher; a frame in which the ball has
`gone` from that touch (the caller's rule: across the band, or far enough from where it was touched) marks it on
its way, once; the next touch by any robot after that ends its way: a handover from the last touch to the next.
From the world's truth only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from protocol.messages import WorldTruth
from station.match.referee import touches

Point = tuple[float, float]


@dataclass(frozen=True)
class Touch:
    """A robot touching the ball: which (colour, number), when (s), where the ball and the robot were (m, world)."""

    robot: tuple[str, int]
    time: float
    ball: Point
    body: Point


@dataclass(frozen=True)
class ChainStep:
    """What one frame did: the touch the ball left (`left`, once per touch; None: none this frame), and the touch
    that ended its way (`handover`: the touch it left and the next one; None: none this frame)."""

    left: Touch | None = None
    handover: tuple[Touch, Touch] | None = None


class TouchChain:
    """Follows the ball from touch to touch; `gone(touch, ball)` says when the ball has left `touch`."""

    def __init__(self, gone: Callable[[Touch, Point], bool]) -> None:
        self.gone = gone
        self.last: Touch | None = None  # the last touch
        self.away = False  # since it, the ball has gone (a pass is on its way)

    def step(self, truth: WorldTruth) -> ChainStep:
        """Follow one frame."""
        ball = (truth.ball[0], truth.ball[1])
        left = None
        if self.last is not None and not self.away and self.gone(self.last, ball):
            self.away, left = True, self.last
        robot = next((r for r in truth.robots if touches(r.pose, ball)), None)
        if robot is None:
            return ChainStep(left)
        touch = Touch((robot.colour, robot.number), truth.time, ball, (robot.pose.x, robot.pose.y))
        handover = (self.last, touch) if self.away and self.last is not None else None
        self.last, self.away = touch, False
        return ChainStep(left, handover)

    def drop(self) -> None:
        """The ball was put back (out, a goal, play stopped): no touch counts any more."""
        self.last, self.away = None, False
