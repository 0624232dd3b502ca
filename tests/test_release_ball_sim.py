"""Letting go of a held ball (player/planner/actions/release_ball.py) on a simulated robot: how soon the ball is off
the chin by the referee's own test (station/match/referee.py's chin point and HOLD_RADIUS), from the moment the
release begins, after a dribble has pressed the ball against the chest.

The whole player runs (sensor-model percepts, My Environment, S-Loc, motion; station/kick_trial.py's set-up: the ball
against the chest, a dribble's walk running); the truth only judges. In matches (model percepts, seed 1) a hold that
the player ended at its limit went on 0.5-1.0 s more by the referee's clock (the walk's own deceleration: a dribble's
forward walk takes about half a second to stop whatever the release's speed), up to 2.74 s of the 3 s call.
"""

from __future__ import annotations

import math

import pytest

from player.planner.actions.action import Cause
from player.planner.actions.release_ball import RELEASE_LIMIT, ReleaseBall
from player.planner.basic_skills import BasicSkills
from player.planner.head_tracking import make_tracker
from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.world_model import BallMemory, WorldModel
from protocol.messages import GroundTruth, HeadRequest, MotionRequest, PlannerState
from sim.body import SimBody
from sim.config import SimConfig
from sim.harness import Harness
from sim.percept_model import SimulatedPercepts, StandIn
from station.kick_trial import AT_CHEST
from station.match.referee import HOLD_RADIUS, chin
from station.player_controllers import CoreController

pytestmark = pytest.mark.timeout(300)

DRIBBLE = 1.0  # s of dribbling before the release begins (the hold's limit ends a dribble)


class _Release:
    """A planner that dribbles for `dribble` s, then runs ReleaseBall until it halts, then stands."""

    def __init__(self, params: PlannerParams, dribble: float) -> None:
        self.params = params
        self.skills = BasicSkills(params, make_tracker(params.head_tracker))
        self.action = ReleaseBall(params)
        self.memory = BallMemory()
        self.dribble = dribble
        self.head = HeadRequest()
        self.state: PlannerState | None = None
        self.started: float | None = None  # s, when the release began
        self.done = False

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        world = WorldModel.build(inputs, self.memory, self.params.ball_lost_time)
        if inputs.time < self.dribble:
            request = self.skills.walk(self.params.dribble_speed, 0.0, 0.0, self.skills.look(1.0, 0.0))
        elif self.done:
            request = self.skills.stand()
        else:
            self.started = inputs.time if self.started is None else self.started
            step = self.action.step(world, self.skills)
            self.done = isinstance(step, Cause)
            request = self.skills.stand() if isinstance(step, Cause) else step
        self.head = request.head
        return request


def off_chin(truth: GroundTruth) -> bool:
    """Whether the referee would see the ball off the robot's chin."""
    cx, cy = chin(truth.robot)
    return math.hypot(truth.ball[0] - cx, truth.ball[1] - cy) > HOLD_RADIUS


def release(params: PlannerParams, seed: int) -> tuple[float, bool]:
    """Dribble, then release: s from the release's start to its halt, and whether the referee saw the ball off the
    chin by then."""
    robot = (-1.0, 0.2, 0.1)
    x, y, th = robot
    ball = (x + AT_CHEST * math.cos(th), y + AT_CHEST * math.sin(th))
    body = SimBody(SimConfig(seed=seed, camera=False, start_pose=robot, ball=ball))
    planner = _Release(params, body.time + DRIBBLE)
    player = CoreController(body, planner=planner)
    player.core.percept_stand_in = StandIn(body, SimulatedPercepts(seed=seed))
    with Harness(body, player, answer_last=True) as harness:
        harness.run(until=lambda truth: planner.started is not None)
        start = body.time
        assert not off_chin(harness.truth()), "the dribble kept the ball at the chin"
        run = harness.run(seconds=RELEASE_LIMIT * params.release_time + 0.5, until=lambda truth: planner.done)
        assert not run.fell
        return body.time - start, off_chin(harness.truth())


@pytest.mark.parametrize("seed", [3, 4])
def test_a_release_ends_only_with_the_ball_off_the_chin(seed: int):
    """Halted at release_time (0.8 s), the ball was still within the referee's hold (0.04 m off the chin point, the
    hold's radius 0.05 m) and the role's grab would have begun a hold of its own while the referee's ran on."""
    params = PlannerParams.load()
    took, off = release(params, seed)
    print(f"the release took {took:.2f} s; off the chin: {off}")
    assert off, f"halted after {took:.2f} s with the ball still held"
    assert took < RELEASE_LIMIT * params.release_time, "it saw the ball go, it did not run out of time"
