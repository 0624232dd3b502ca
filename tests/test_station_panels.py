"""The monitor page fed with messages directly, as a replay will feed it: no player, a real viser server."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocol.messages import (
    CameraImage,
    CrashReport,
    GameState,
    GroundTruth,
    JointStates,
    Odometry,
    PlayerStatus,
    Pose2D,
    TextLog,
    Welcome,
)
from protocol.robot import CAMERA_HEIGHT, CAMERA_WIDTH, NUM_JOINTS
from station.imaging import yuv_to_rgb
from station.link import CONNECTED, DISCONNECTED, LinkState
from station.panels.connection import ConnectionPanel
from station.panels.field import compose, inverse
from station.panels.html import BAD
from station.ui import StationUI
from tests.rigs import viser_server


@pytest.fixture(scope="module")
def ui():
    with viser_server() as server:
        yield StationUI(server, "replay.mcap", command=None)


def truth(x: float, y: float, theta: float, ball: tuple[float, float, float] = (1.0, 0.5, 0.042)) -> GroundTruth:
    return GroundTruth(0.0, Pose2D(x, y, theta), 0.12, 0.0, 0.0, ball, (0.0, 0.0, 0.0))


def test_every_page_panel_takes_its_messages(ui):
    image = np.full((CAMERA_HEIGHT, CAMERA_WIDTH, 3), (120, 90, 160), np.uint8)
    messages = [
        CameraImage(1.0, 30, image),
        PlayerStatus(1.0, 30, 29.5, 0.98, 3.2, 1, 7, 2, refused=344),
        GameState("PLAYING", our_score=2, their_score=1, secs_remaining=125, penalty="PUSHING"),
        JointStates(1.0, np.zeros(NUM_JOINTS, np.float32), np.full(NUM_JOINTS, math.radians(20), np.float32)),
        TextLog(1.0, "WARNING", "player.core", "ball <lost>"),
        CrashReport(1.0, 30, "planner", "ValueError: x", "Traceback...\nValueError: x\n"),
    ]
    for message in messages:
        ui.handle(message)
    ui.render()
    assert ui.camera.shown == 1
    assert ui.status.content.count("29.5 fps") == 1 and "0.98" in ui.status.content
    assert "commands refused (busy)" in ui.status.content and "344" in ui.status.content
    game = ui.game.content
    assert "PLAYING" in game and "2 : 1" in game and "2:05 left" in game and "PUSHING" in game
    joints = ui.joints.content
    assert "head_pan" in joints and "20.0" in joints and "#b3261e" in joints  # 20 deg behind: highlighted
    assert "ball &lt;lost&gt;" in ui.log.content, "log text is escaped, not interpreted as HTML"
    assert ui.log.text.splitlines()[-1] == "1.00 CRASH planner at frame 30: ValueError: x"


def test_field_places_robot_ball_and_the_odometry_ghost_anchored_on_the_truth(ui):
    ui.field.realign()
    ui.handle(truth(1.0, -0.5, math.pi / 2))
    ui.handle(Odometry(0.0, Pose2D(0.3, 0.0, 0.0)))  # the robot's own frame: it thinks it walked 0.3 m
    ui.render()
    assert np.allclose(ui.field.robot.position, (1.0, -0.5, 0.12))
    assert np.allclose(ui.field.ball.position, (1.0, 0.5, 0.042))
    assert np.allclose(ui.field.odometry.position, (1.0, -0.5, 0.12)), "anchored: starts on the truth"
    ui.handle(Odometry(0.1, Pose2D(0.5, 0.0, 0.0)))  # 0.2 m further forward, i.e. along +y in the field
    ui.render()
    assert np.allclose(ui.field.odometry.position, (1.0, -0.3, 0.12), atol=1e-6)


def test_pose_algebra():
    a = Pose2D(1.0, 2.0, 0.7)
    identity = compose(a, inverse(a))
    assert max(abs(identity.x), abs(identity.y), abs(identity.theta)) < 1e-12
    assert compose(Pose2D(0.0, 0.0, math.pi / 2), Pose2D(1.0, 0.0, 0.0)).y == pytest.approx(1.0)


def test_connection_panel_names_the_player_or_the_reason():
    with viser_server() as server:
        connection = ConnectionPanel(server, "127.0.0.1:54000")
        welcome = Welcome(1, "player 3-4", 3, 4, (), ())
        connection.show_state(LinkState(CONNECTED, welcome=welcome))
        shown = connection.content
        assert "connected" in shown and "player 3-4" in shown and "team <b>3</b>" in shown
        connection.show_state(LinkState(DISCONNECTED, "cannot connect to 127.0.0.1:9: Connection refused"))
        shown = connection.content
        assert "disconnected" in shown and "Connection refused" in shown and "retrying" in shown


def test_a_replay_only_station_says_so_calmly_and_what_its_panels_wait_for():
    with viser_server() as server:
        page = StationUI(server, "no player (replay)", command=None)
        page.show_state(LinkState(DISCONNECTED, "stopped"))  # what a replay-only StationApp tells its page
        shown = page.connection.content
        assert "replay only" in shown and "disconnected" not in shown and BAD[0] not in shown
        assert "open a log" in page.status.content


def test_a_live_page_says_what_it_waits_for():
    with viser_server() as server:
        page = StationUI(server, "127.0.0.1:54000", command=lambda *a, **k: None)
        assert "compiles its kernels" in page.status.content
        assert "connecting" in page.connection.content


def test_head_controls_are_disabled_without_a_player(ui):
    assert ui.head.scan.disabled and all(s.disabled for s in ui.head.sliders.values())
    assert "replay" in ui.head.feedback


def test_yuv_conversion_keeps_grey_grey_and_refuses_other_shapes():
    grey = np.full((2, 2, 3), (128, 128, 128), np.uint8)
    assert np.abs(yuv_to_rgb(grey).astype(int) - 128).max() <= 1
    with pytest.raises(ValueError, match="H x W x 3 uint8"):
        yuv_to_rgb(np.zeros((2, 2), np.uint8))
