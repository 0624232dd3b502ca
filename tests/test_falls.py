"""sim.falls on the simulated robot: real falls (dropped, pushed over, legs giving way, an absurd walk) are falls;
standing, walking and kicking are not, with a margin."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest

from player.motion.walk_params import load_walk_params
from protocol.messages import GroundTruth, HeadRequest, JointTargets, MotionRequest, Pose2D, SensorFrame
from protocol.robot import JOINT_INDEX, LEGS, NUM_JOINTS
from sim.body import SimBody
from sim.config import SimConfig
from sim.falls import FALL_HEIGHT, FALL_TILT, fallen, tilt
from sim.harness import Harness
from station.motion_run import MotionRun

pytestmark = pytest.mark.timeout(300)

KICK_MARGIN = 0.1  # rad: a kick leans at least this much less than FALL_TILT


def truth(height: float, roll: float = 0.0, pitch: float = 0.0) -> GroundTruth:
    return GroundTruth(0.0, Pose2D(0.0, 0.0, 0.0), height, roll, pitch, (1.0, 1.0, 0.04), (0.0, 0.0, 0.0))


def test_the_lean_is_the_angle_of_the_up_axis_not_roll_and_pitch_apart() -> None:
    assert tilt(truth(0.1, 0.8, 0.8)) == pytest.approx(math.acos(math.cos(0.8) ** 2))
    assert fallen(truth(0.1, 0.8, 0.8)), "leaning over a diagonal by more than either angle says"
    assert not fallen(truth(0.1, 0.5, 0.5)) and fallen(truth(0.1, math.pi, 0.0))


@pytest.fixture(scope="module")
def run():
    with MotionRun(seed=3) as r:
        yield r


def extremes(r: MotionRun) -> list[tuple[float, float]]:
    """(lean, height) of every frame the harness answers from now on."""
    seen: list[tuple[float, float]] = []
    r.harness.on_frame = lambda frame, t: seen.append((tilt(t), t.robot_height))
    return seen


def test_standing_walking_and_kicking_are_not_falls(run: MotionRun) -> None:
    run.place(-1.0, 0.0, 0.0)
    seen = extremes(run)
    assert run.run(1.0)
    for request in ((0.25, 0.0, 0.0), (0.0, 0.12, 0.0), (0.1, 0.0, 1.2)):
        assert run.walk(3.0, *request), request
    leans, heights = zip(*seen)
    assert max(leans) < FALL_TILT - 0.2 and min(heights) > FALL_HEIGHT + 0.01, (max(leans), min(heights))
    run.body.place_ball(-0.3, 10.0)  # the kicks swing at nothing: the lean is the robot's own
    seen = extremes(run)
    for name in ("kick_forward", "head_kick"):
        run.motion.play(name)  # from the stopped walk (the manager stops it first), as the planner kicks
        assert run.run(run.motion.actions[name].duration + 1.0), name
        run.motion.release()
    run.harness.on_frame = None
    leans, heights = zip(*seen)
    # kick_forward from a stop leans up to 0.86 rad, at the end of its swing (0.72 played out of a turning walk)
    assert max(leans) < FALL_TILT - KICK_MARGIN and min(heights) > FALL_HEIGHT + 0.01, (max(leans), min(heights))


def test_the_lowest_body_the_walk_parameters_allow_is_not_a_fall(run: MotionRun) -> None:
    low = load_walk_params().replace(hF=0.07, hB=0.08)  # the ranges' lower ends (walk_params.NUMERIC)
    run.motion.set_params(low)
    try:
        run.place(-1.0, 0.0, 0.0)
        seen = extremes(run)
        assert run.run(1.0)
        for request in ((0.25, 0.0, 0.0), (-0.25, 0.0, 0.0), (0.0, 0.12, 0.0), (0.0, 0.0, 1.2)):
            assert run.walk(2.0, *request), request
        run.harness.on_frame = None
    finally:
        run.motion.set_params(run.motion.defaults)
    assert min(height for _, height in seen) > FALL_HEIGHT + 0.01, "a walk the parameters allow is never down"


@pytest.mark.parametrize("roll", [math.pi / 2, -math.pi / 2, math.pi], ids=["right side", "left side", "back"])
def test_a_robot_dropped_on_its_side_or_back_has_fallen(run: MotionRun, roll: float) -> None:
    run.place(0.0, 0.0, 0.0, roll=roll)
    assert not run.run(0.6)
    assert fallen(run.truth())


def test_a_robot_pushed_over_has_fallen(run: MotionRun) -> None:
    run.place(0.0, 0.0, 0.0)
    assert run.run(0.5)
    client, robot = run.body.client, run.body.robot.body
    for _ in range(10):  # 40 ms of a hard shove on its side, above the centre
        client.applyExternalForce(robot, -1, [0.0, 150.0, 0.0], [0.0, 0.0, 0.03], pybullet.LINK_FRAME)
        client.stepSimulation()
    assert not run.run(0.5)


class Splayed:
    """All four legs straight out sideways: the body drops onto its belly, level."""

    def start(self, frame: SensorFrame) -> None:
        """Nothing to start."""

    def step(self, frame: SensorFrame) -> JointTargets:
        row = np.zeros(NUM_JOINTS, dtype=np.float32)
        for leg in LEGS:
            row[JOINT_INDEX[f"{leg}_abductor"]] = 1.5
        return JointTargets(row[np.newaxis, :], frame.time)


def test_a_robot_whose_legs_give_way_has_fallen_though_level() -> None:
    with Harness(SimBody(SimConfig(seed=1, camera=False)), Splayed()) as harness:
        assert harness.run(2.0).fell
        down = harness.truth()
    assert fallen(down) and tilt(down) < 0.3 and down.robot_height < FALL_HEIGHT


def test_walking_with_absurd_parameters_falls(run: MotionRun) -> None:
    absurd = load_walk_params().replace(pStep=120, fLocH=0.04, bLocH=0.04, fLocDH=0.035, bLocDH=0.035)
    run.motion.set_params(absurd)
    try:
        run.place(-1.5, 0.0, 0.0)
        assert not run.run(4.0, MotionRequest(0.5, 0.0, 0.0, HeadRequest(), special_action=""))
    finally:
        run.motion.set_params(run.motion.defaults)
