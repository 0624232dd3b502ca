"""A scripted route (`--planner route`): the robot walks a square by the clock, head scanning.

The route is a list of legs (duration, forward, left, turn), repeated. It is open loop (it does not
use localization), so it drifts over minutes; it is there to show the walk, not to play.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.planner.inputs import PlannerInputs
from protocol.messages import HeadRequest, MotionRequest, PlannerState


@dataclass(frozen=True)
class RouteLeg:
    """Walk at (forward m/s, left m/s, turn rad/s CCW) for `duration` s."""

    duration: float  # s
    forward: float = 0.0  # m/s
    left: float = 0.0  # m/s
    turn: float = 0.0  # rad/s


SIDE = 0.8  # m, the square's side
SPEED = 0.15  # m/s
TURN_RATE = 0.8  # rad/s

#: A square, counter-clockwise: walk a side, turn a quarter on the spot, four times.
SQUARE: tuple[RouteLeg, ...] = (
    RouteLeg(SIDE / SPEED, forward=SPEED),
    RouteLeg(math.pi / 2 / TURN_RATE, turn=TURN_RATE),
) * 4


class ScriptedRoute:
    """Walks `route` over and over from the first call on; a penalised robot stands still."""

    def __init__(self, route: tuple[RouteLeg, ...] = SQUARE) -> None:
        if not route or any(leg.duration <= 0 for leg in route):
            raise ValueError("a route needs at least one leg, each of positive duration")
        self.route = route
        self.head: HeadRequest = HeadRequest(scan=True)  # set_head / head_scan commands change it
        self.state: PlannerState | None = None  # nothing for the planner monitor
        self._start: float | None = None

    @property
    def period(self) -> float:
        """s, one round of the route."""
        return sum(leg.duration for leg in self.route)

    def leg_at(self, elapsed: float) -> RouteLeg:
        """The leg of the route `elapsed` s after the start."""
        t = elapsed % self.period
        for leg in self.route:
            if t < leg.duration:
                return leg
            t -= leg.duration
        return self.route[-1]

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        """The motion request for this camera frame."""
        if inputs.game.penalty != "NONE":
            return MotionRequest(head=HeadRequest(), special_action="stand")
        if self._start is None:
            self._start = inputs.time
        leg = self.leg_at(inputs.time - self._start)
        return MotionRequest(forward=leg.forward, left=leg.left, turn=leg.turn, head=self.head)
