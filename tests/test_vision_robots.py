"""Robots seen (issue 15): uniform colour classes, robot percepts from real arena images, their memory in My
Environment, and the planner's obstacles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from player.localization.my_environment import MEParams, MyEnvironment
from player.localization.odometry import NO_MOTION, Motion
from player.localization.seen_robots import SeenRobots, SeenRobotsParams
from player.planner.inputs import PlannerInputs
from player.planner.world_model import BallMemory, WorldModel
from player.vision.colour_table import ColourTable, load_colour_table
from player.vision.colours import Colour
from protocol.codec import decode, encode
from protocol.messages import Environment, GameState, Percept, Percepts, Pose2D
from sim.labels import Label
from station.calibration.samples import SimFrameSource
from tests.robot_scenes import Placed, RobotScenes, match, robot_percepts

BEARING_TOLERANCE = math.radians(3.0)  # rad
DISTANCE_TOLERANCE = 0.15  # relative
UNIFORM_RECALL = 0.97  # share of a uniform's labelled pixels the shipped table gives its class, at least
CONFUSED = 0.01  # share of the ball's, the pink bands' or the sky-blue's pixels taken for a uniform, at most


@pytest.fixture(scope="module")
def scenes():
    with RobotScenes(red=2, blue=1) as s:
        yield s


@pytest.mark.parametrize(
    "red, blue",
    [((1.0, 0.3), (1.6, -0.25)), ((0.6, -0.35), (2.0, 0.15)), ((1.8, 0.05), (0.8, 0.35))],
)
def test_a_red_and_a_blue_robot_are_found_where_they_stand(scenes, red, blue):
    truth = [Placed("red", *red, heading=math.pi / 2), Placed("blue", *blue, heading=-math.pi / 3)]
    _, result, _ = scenes.show(truth)
    found = robot_percepts(result)
    assert len(found) == 2, found
    for t in truth:
        m = match(found, t)
        assert m is not None, (t, found)
        colour, distance, bearing = m
        assert colour == t.uniform
        assert abs(bearing - t.bearing) <= BEARING_TOLERANCE, (t, m)
        assert abs(distance - t.distance) <= DISTANCE_TOLERANCE * t.distance, (t, m)


def test_a_robot_without_uniform_and_the_ball_are_no_robots(scenes):
    _, result, labels = scenes.show([Placed("", 1.0, 0.2)], ball=(0.7, -0.2))
    assert (labels == Label.ROBOT).sum() > 500, "the plain robot is in view"
    assert robot_percepts(result) == []
    assert [p.kind for p in result.percepts.objects if p.kind == "ball"] == ["ball"]


def test_a_robot_behind_the_camera_robot_or_out_of_view_is_not_seen(scenes):
    _, result, labels = scenes.show([])
    assert not ((labels == Label.ROBOT_RED) | (labels == Label.ROBOT_BLUE)).any()
    assert robot_percepts(result) == []


def test_the_shipped_table_tells_the_uniforms_from_the_ball_the_pink_and_the_sky_blue():
    table = load_colour_table()
    with SimFrameSource(seed=4242) as source:
        frames = source.frames(24)
    truth = np.concatenate([f.colours.ravel() for f in frames])
    got = np.concatenate([table.classify(f.yuv).ravel() for f in frames])
    for colour in (Colour.RED, Colour.BLUE):
        mine = truth == colour
        assert mine.sum() > 200, f"{colour.name}: too few pixels to judge"
        assert (got[mine] == colour).mean() >= UNIFORM_RECALL, colour.name
    for colour, other in ((Colour.ORANGE, Colour.RED), (Colour.PINK, Colour.RED), (Colour.SKYBLUE, Colour.BLUE)):
        mine = truth == colour
        assert mine.sum() > 200, f"{colour.name}: too few pixels to judge"
        assert (got[mine] == other).mean() <= CONFUSED, f"{colour.name} taken for {other.name}"


def test_a_table_of_the_seven_classes_before_the_uniforms_still_loads():
    cells = np.zeros((1, 16, 64, 64), np.uint8)
    data = bytearray(ColourTable(cells).to_bytes())
    data[20:22] = (7).to_bytes(2, "little")  # the classes field of a table written before RED and BLUE
    assert ColourTable.from_bytes(bytes(data)).classify(np.zeros((2, 2, 3), np.uint8)).max() == 0


def test_an_old_percept_message_decodes_and_a_robot_percept_round_trips():
    p = Percept(kind="robot", name="blue", distance=1.2, bearing=-0.3, confidence=0.9, image_box=(1, 2, 3, 4))
    assert decode(encode(Percepts(1.0, 30, (p,)))).message.objects == (p,)
    old = Percept(kind="ball", name="ball", distance=0.5, bearing=0.1, confidence=1.0)
    assert decode(encode(old)).message == old


def _robot(colour: str, distance: float, bearing: float, confidence: float = 0.8) -> Percept:
    return Percept(kind="robot", name=colour, distance=distance, bearing=bearing, confidence=confidence)


def test_seen_robots_follow_the_odometry_take_their_percepts_and_forget():
    robots = SeenRobots(SeenRobotsParams(memory=1.0))
    out = robots.update((_robot("red", 1.0, 0.0), _robot("blue", 2.0, 0.5)), NO_MOTION, 0.0)
    assert sorted(o.name for o in out) == ["blue", "red"]
    # Walk 0.3 m forward: the red robot, ahead, is 0.7 m away; seen again there it stays one robot.
    out = robots.update((_robot("red", 0.72, 0.0),), Motion(0.3, 0.0, 0.0), 0.5)
    red = [o for o in out if o.name == "red"]
    assert len(red) == 1 and red[0].records == 2 and abs(red[0].distance - 0.71) < 0.02
    blue = next(o for o in out if o.name == "blue")
    assert blue.age == pytest.approx(0.5) and blue.confidence < 0.8  # remembered, fading
    out = robots.update((), NO_MOTION, 1.2)
    assert [o.name for o in out] == ["red"]  # blue last seen 1.2 s ago: forgotten
    assert robots.update((), NO_MOTION, 1.6) == ()


def test_seen_robots_are_bounded_and_refuse_bad_percepts():
    robots = SeenRobots(SeenRobotsParams(max_tracks=3))
    for k in range(10):
        robots.update((_robot("red", 2.0, 0.6 * k),), NO_MOTION, 0.1 * k)  # each a robot apart from the others
    assert len(robots.tracks) == 3 and robots.evicted == 7
    robots.update((_robot("green", 1.0, 0.0), _robot("red", math.nan, 0.0), _robot("blue", -1.0, 0.0)), NO_MOTION, 1.0)
    assert robots.refused == 3 and len(robots.tracks) == 3


def test_my_environment_keeps_the_robots_and_the_world_model_tells_mates_from_opponents():
    me = MyEnvironment(MEParams())
    percepts = Percepts(0.0, 0, (_robot("red", 1.0, 0.2), _robot("blue", 1.5, -0.4)))
    env = me.update(percepts, Pose2D(0.0, 0.0, 0.0))
    assert me.dropped == 0
    assert sorted(o.name for o in env.objects if o.kind == "robot") == ["blue", "red"]
    inputs = PlannerInputs(time=0.0, game=GameState("PLAYING"), environment=Environment(0.0, 0, env.objects))
    world = WorldModel.build(inputs, BallMemory(), 2.0, colour="blue")
    assert [(r.colour, r.mate) for r in world.robots] == [("red", False), ("blue", True)]  # nearest first
    assert world.robots[0].distance == pytest.approx(1.0)
