"""Scripted simulator runs for the localization benchmark: a route around the field, a random walk, a kidnap.

A scenario drives the walking robot the way a planner would (the Core calls `step(inputs)` for a
MotionRequest, with the head scanning), but it may look at the simulator's ground truth:
it is the test's driver, not the player. `events` says when to carry the robot elsewhere
(SimBody.place_robot: the odometry does not see it), which makes the kidnap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from player.planner.inputs import PlannerInputs
from protocol import field
from protocol.angles import wrap
from protocol.messages import HeadRequest, MotionRequest, PlannerState, Pose2D
from sim.body import SimBody

FORWARD = 0.2  # m/s, walking speed along a route
TURN_GAIN = 2.0  # rad/s per rad of heading error
MAX_TURN = 1.2  # rad/s
REACHED = 0.25  # m: a waypoint this close is reached
EDGE = 0.5  # m from the carpet's edge: the random walk turns back to the centre


#: Where a kidnap without a given pose carries the robot: the one of these farthest from where it is.
KIDNAP_PLACES: tuple[Pose2D, ...] = (
    Pose2D(1.2, 0.8, 2.5),
    Pose2D(-1.2, -0.8, -0.6),
    Pose2D(1.2, -0.8, 2.0),
    Pose2D(-1.2, 0.8, -1.0),
)


@dataclass(frozen=True)
class Kidnap:
    """At `time` (s into the run) the robot is carried to `pose` (field frame; None: see `destination`)."""

    time: float
    pose: Pose2D | None = None

    def destination(self, now: Pose2D) -> Pose2D:
        """Where the robot, now at `now`, is carried: `pose`, or the farthest of KIDNAP_PLACES."""
        if self.pose is not None:
            return self.pose
        return max(KIDNAP_PLACES, key=lambda p: math.hypot(p.x - now.x, p.y - now.y))


@dataclass(frozen=True)
class Scenario:
    """One scripted run: its name, length, start pose, and seed of the simulator and the sensor model."""

    name: str
    duration: float  # s
    start: Pose2D
    seed: int = 0
    kidnaps: tuple[Kidnap, ...] = ()


#: A loop around the field inside the lines, counter-clockwise, corners cut.
ROUTE: tuple[tuple[float, float], ...] = ((-1.6, -0.9), (1.6, -0.9), (1.9, 0.0), (1.6, 0.9), (-1.6, 0.9), (-1.9, 0.0))


def scenarios(duration: float = 60.0, seed: int = 0) -> tuple[Scenario, ...]:
    """The three runs of the benchmark: route, random walk, and a route with a kidnap halfway."""
    start = Pose2D(-1.9, 0.0, -math.pi / 2)
    kidnap = Kidnap(duration / 2)  # to the farthest of KIDNAP_PLACES
    return (
        Scenario("route", duration, start, seed),
        Scenario("random_walk", duration, Pose2D(0.0, 0.0, 0.0), seed + 1),
        Scenario("kidnap", duration, start, seed + 2, (kidnap,)),
    )


class Driver:
    """Walks a scenario: the route (route and kidnap) or a random walk; the head scans all the time."""

    def __init__(self, scenario: Scenario, body: SimBody) -> None:
        self.scenario = scenario
        self.body = body
        self.head = HeadRequest(scan=True)
        self.state: PlannerState | None = None  # nothing for the planner monitor
        self._waypoint = 0
        self._rng = np.random.default_rng(scenario.seed)
        self._walk = (0.0, 0.0, 0.0)  # forward, left, turn of the random walk's current leg
        self._leg_ends = 0.0  # s

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        """The motion request for this camera frame (the game is ignored: the run always plays)."""
        truth = self.body.ground_truth().robot
        if self.scenario.name == "random_walk":
            forward, left, turn = self._random(truth, inputs.time)
        else:
            forward, left, turn = self._route(truth)
        return MotionRequest(forward=forward, left=left, turn=turn, head=self.head)

    def _route(self, truth: Pose2D) -> tuple[float, float, float]:
        x, y = ROUTE[self._waypoint]
        if math.hypot(x - truth.x, y - truth.y) < REACHED:
            self._waypoint = (self._waypoint + 1) % len(ROUTE)
            x, y = ROUTE[self._waypoint]
        return self._towards(truth, x, y, FORWARD)

    def _random(self, truth: Pose2D, time: float) -> tuple[float, float, float]:
        hx, hy = field.CARPET_LENGTH / 2 - EDGE, field.CARPET_WIDTH / 2 - EDGE
        if abs(truth.x) > hx or abs(truth.y) > hy:
            return self._towards(truth, 0.0, 0.0, FORWARD * 0.5)
        if time >= self._leg_ends:
            rng = self._rng
            self._walk = (rng.uniform(-0.05, 0.25), rng.uniform(-0.1, 0.1), rng.uniform(-1.0, 1.0))
            self._leg_ends = time + rng.uniform(1.0, 3.0)
        return self._walk

    @staticmethod
    def _towards(truth: Pose2D, x: float, y: float, speed: float) -> tuple[float, float, float]:
        error = wrap(math.atan2(y - truth.y, x - truth.x) - truth.theta)
        turn = max(-MAX_TURN, min(MAX_TURN, TURN_GAIN * error))
        forward = speed * max(0.0, math.cos(error))  # turn on the spot first when facing away
        return forward, 0.0, turn
