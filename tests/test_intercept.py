"""The intercept (player/planner/intercept.py) on staged ball rolls in the real simulator: a standing robot watches
a ball rolled past it through its whole player (sensor-model percepts, My Environment, S-Loc); from its own
estimates it predicts where it would meet the ball, and the simulator's truth says the ball did pass there."""

from __future__ import annotations

import math

import pytest

from player.planner.basic_skills import BasicSkills
from player.planner.head_tracking import make_tracker
from player.planner.inputs import PlannerInputs
from player.planner.intercept import Intercept, RollTracker, intercept, launch_speed, roll_time, rolled
from player.planner.params import PlannerParams
from player.planner.world_model import BallMemory, WorldModel
from protocol.messages import GroundTruth, HeadRequest, MotionRequest, PlannerState, SensorFrame
from sim.body import SimBody
from sim.config import SimConfig
from sim.harness import Harness
from sim.percept_model import SimulatedPercepts, StandIn
from station.player_controllers import CoreController

pytestmark = pytest.mark.timeout(300)
WALK_SPEED = 0.2  # m/s, the receiver's walk in the prediction
PREDICT_AFTER = 0.7  # s of watching the roll before predicting
#: m: the prediction, made with the ball 1.5 to 2 m away, holds to about a robot's width (the receiver predicts
#: again every frame, and nearer the ball the sightings are better)
REACH = 0.25


class _Watcher:
    """Stands, tracks the ball, and after PREDICT_AFTER s of its roll predicts the intercept once."""

    def __init__(self, start: float) -> None:
        self.params = PlannerParams.load()
        self.skills = BasicSkills(self.params, make_tracker(self.params.head_tracker))
        self.memory = BallMemory()
        self.tracker = RollTracker()
        self.start = start
        self.head = HeadRequest()
        self.state: PlannerState | None = None
        self.predicted: tuple[float, Intercept, tuple[float, float]] | None = None  # (time, intercept, ball field)

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        world = WorldModel.build(inputs, self.memory, self.params.ball_lost_time)
        ball = world.ball
        if ball is not None and ball.seen_now:
            self.tracker.update(world.time, ball.field_position)
        velocity = self.tracker.velocity()
        if self.predicted is None and world.time >= self.start + PREDICT_AFTER and ball is not None and velocity:
            assert world.pose is not None
            c, s = math.cos(world.pose.theta), math.sin(world.pose.theta)
            robot_velocity = (c * velocity[0] + s * velocity[1], -s * velocity[0] + c * velocity[1])
            point = intercept((ball.x, ball.y), robot_velocity, WALK_SPEED)
            self.predicted = (world.time, point, world.to_field(point.x, point.y) or (0.0, 0.0))
        request = self.skills.stand(self.skills.track_ball(ball))
        self.head = request.head
        return request


def test_the_roll_model_matches_the_simulators_ball_figures() -> None:
    """sim/world.py's tuning: a ball rolled at 1 m/s stops after about 1.5 m, at 0.5 m/s after 0.45 m."""
    assert rolled(1.0, roll_time(1.0)) == pytest.approx(1.5, abs=0.15)
    assert rolled(0.5, roll_time(0.5)) == pytest.approx(0.45, abs=0.06)
    assert rolled(launch_speed(2.0), 99.0) == pytest.approx(2.0, abs=0.01)


def test_a_ball_that_lies_still_is_met_where_it_lies_and_a_fast_one_farther_on() -> None:
    assert intercept((1.0, 0.5), (0.0, 0.0), 0.2) == Intercept(1.0, 0.5, 0.0, True)
    crossing = intercept((0.5, 0.8), (0.0, -0.8), 0.3, reach=0.1)
    assert crossing.in_time and crossing.x == 0.5 and -0.3 < crossing.y < 0.3 and crossing.time > 0
    too_fast = intercept((1.0, 1.0), (0.0, -1.0), 0.2)  # passes 1 m ahead before a 0.2 m/s robot gets there
    assert not too_fast.in_time and too_fast.y == pytest.approx(1.0 - rolled(1.0, 99.0))
    away = intercept((1.0, 0.0), (1.5, 0.0), 0.2)
    assert not away.in_time and away.x == pytest.approx(1.0 + rolled(1.5, 99.0))


@pytest.mark.parametrize(
    ("ball", "velocity"),
    [((1.6, 0.9), (-0.55, -0.45)), ((2.2, -0.3), (-0.9, 0.1))],
    ids=["across", "towards"],
)
def test_the_ball_passes_where_the_robot_predicts_it_meets_it(ball, velocity) -> None:
    body = SimBody(SimConfig(seed=3, camera=False, start_pose=(0.0, 0.0, 0.0), ball=ball))
    watcher = _Watcher(start=body.time + 1.0)
    player = CoreController(body, planner=watcher)
    player.core.percept_stand_in = StandIn(body, SimulatedPercepts(seed=3))
    track: list[GroundTruth] = []

    def note(frame: SensorFrame, truth: GroundTruth) -> None:
        track.append(truth)

    with Harness(body, player, on_frame=note, answer_last=True) as harness:
        harness.run(1.0)  # the robot stands and finds the ball lying still, then it is rolled
        body.place_ball(ball[0], ball[1], velocity[0], velocity[1])
        watcher.start = body.time
        harness.run(6.0)
    assert watcher.predicted is not None, "the robot predicted an intercept"
    when, point, at = watcher.predicted
    arrival = when + point.time
    truth = min(track, key=lambda t: abs(t.time - arrival))
    miss = math.dist(at, truth.ball[:2])
    assert miss < REACH, f"the ball was {miss:.2f} m from the predicted intercept {at} at {arrival:.2f} s"
    nearest = min(math.dist(at, t.ball[:2]) for t in track)
    assert nearest < REACH, f"the ball passed {nearest:.2f} m from the intercept"
    then = min(track, key=lambda t: abs(t.time - when))
    assert math.dist(then.ball[:2], truth.ball[:2]) > REACH, "the test can fail: the ball moved on meanwhile"
