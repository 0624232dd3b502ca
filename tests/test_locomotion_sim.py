"""The walk, the special actions, the get-up and the head aim on the simulated robot, against ground truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from player.motion.gaits import GAITS
from player.motion.head_kinematics import camera_pose
from player.motion.walk_params import load_walk_params
from protocol import robot
from protocol.angles import wrap
from protocol.messages import HeadRequest, MotionRequest
from sim.camera import Camera
from sim.falls import fallen
from station.motion_run import MotionRun, displacement

pytestmark = pytest.mark.timeout(300)


@pytest.fixture(scope="module")
def trial():
    with MotionRun(seed=2) as t:
        yield t


def pose(trial: MotionRun) -> tuple[float, float, float]:
    g = trial.truth().robot
    return g.x, g.y, g.theta


@pytest.mark.parametrize("gait", list(GAITS))
def test_every_gait_walks_forward_for_10_s_without_falling(trial, gait):
    trial.motion.set_params(load_walk_params().replace(gait=gait))
    trial.place(-1.5, 0.0, 0.0)
    start = pose(trial)
    try:
        assert trial.walk(10.0, forward=0.15), f"{gait} fell"
    finally:
        trial.motion.set_params(trial.motion.defaults)
    moved = displacement(*start, *pose(trial))
    assert moved.forward > 0.4, f"{gait} walked only {moved.forward:.2f} m in 10 s"
    assert abs(moved.left) < 0.5 * moved.forward


@pytest.mark.parametrize(
    "request_, check",
    [
        ((0.0, 0.08, 0.0), lambda d: d.left > 0.1 and abs(d.turn) < 0.5),
        ((0.0, -0.08, 0.0), lambda d: d.left < -0.1 and abs(d.turn) < 0.5),
        ((0.0, 0.0, 0.8), lambda d: d.turn > 1.0 and d.distance < 0.15),
        ((0.0, 0.0, -0.8), lambda d: d.turn < -1.0 and d.distance < 0.15),
        ((0.12, 0.0, 0.4), lambda d: d.forward > 0.15 and d.left > 0.02 and d.turn > 0.5),
        ((-0.1, 0.0, 0.0), lambda d: d.forward < -0.1),
    ],
    ids=["left", "right", "ccw", "cw", "forward+ccw", "backward"],
)
def test_walk_requests_move_the_robot_in_the_commanded_direction(trial, request_, check):
    """Signs against ground truth: left is +y, turn is counter-clockwise (erratum 10)."""
    trial.place(0.0, 0.0, 0.3)
    trial.walk(0.5, *request_)  # ramp up
    start = pose(trial)
    assert trial.walk(2.5, *request_)  # short enough that a turn stays within half a revolution
    moved = displacement(*start, *pose(trial))
    assert check(moved), moved


ACTIONS = ["stand", "sit", "kick_forward", "kick_left", "kick_right", "head_kick", "grab_ball"]


@pytest.mark.parametrize("name", ACTIONS)
def test_each_special_action_ends_with_the_robot_standing(trial, name):
    trial.place(-1.0, 0.0, 0.0)
    trial.body.place_ball(-0.8, 0.0)
    action = trial.motion.actions[name]
    trial.motion.play(name)
    trial.run(action.duration + 1.0)
    truth = trial.truth()
    assert not fallen(truth), (name, truth)
    trial.motion.release()
    trial.body.place_ball(1.0, 1.0)


@pytest.mark.parametrize("roll, action", [(-math.pi / 2, "get_up_left"), (math.pi / 2, "get_up_right")])
def test_the_robot_gets_up_from_either_side(trial, roll, action):
    trial.place(0.0, 0.0, 0.0, roll=roll)
    trial.run(0.6)
    assert fallen(trial.truth())
    trial.run(0.6)
    assert trial.motion.fallen, "the accelerometer sees the fall"
    assert trial.motion.playing is not None and trial.motion.playing.action.name == action
    trial.run(6.0)
    assert not fallen(trial.truth()), trial.truth()
    assert not trial.motion.fallen


def test_look_at_points_the_simulated_camera_at_a_point_on_the_field(trial):
    trial.place(0.0, 0.0, 0.5)
    target = (0.8, 0.4, 0.0)  # m, robot frame: ahead and to the left, on the carpet
    trial.run(2.0, MotionRequest(head=HeadRequest(look_at=target), special_action="stand"))
    g = trial.truth().robot
    c, s = math.cos(g.theta), math.sin(g.theta)
    world = np.array([g.x + c * target[0] - s * target[1], g.y + s * target[0] + c * target[1], target[2]])
    eye, rotation = Camera.pose(*trial.body.robot.head_pose())
    to = world - eye
    angle = math.degrees(math.acos(float(rotation[:, 0] @ to) / float(np.linalg.norm(to))))
    assert angle < 4.0, f"the camera looks {angle:.1f} deg away from the point"
    head = trial.body.robot.joint_angles()[[robot.JOINT_INDEX[n] for n in robot.HEAD_JOINTS]]
    assert camera_pose(*head)[1][1] > 0, "it looks left"


def test_the_demo_route_walks_a_square():
    """The scripted-route planner (the demo's default) walks a side of its square, turns left, and goes on."""
    from player.planner.scripted_route import SIDE, ScriptedRoute
    from sim.body import SimBody
    from sim.config import SimConfig
    from sim.harness import Harness
    from station.player_controllers import CoreController

    route = ScriptedRoute()
    body = SimBody(SimConfig(seed=4, camera=False))
    with Harness(body, CoreController(body, planner=route), answer_last=True) as harness:
        first_side, first_turn = route.route[0].duration, route.route[1].duration
        start = harness.truth().robot
        harness.run(first_side + 0.3)
        after_side = harness.truth().robot
        harness.run(first_turn + 0.7)
        after_turn = harness.truth().robot
    side = displacement(start.x, start.y, start.theta, after_side.x, after_side.y, after_side.theta)
    assert 0.6 * SIDE < side.forward < 1.3 * SIDE and abs(side.turn) < 0.5
    turned = wrap(after_turn.theta - after_side.theta)
    assert 0.8 < turned < 2.2, "about a quarter turn to the left"
