"""The vision monitors: switchable, subscribing only to what they show, drawn from real vision output;
and the Core publishing vision's streams only to a station that wants them."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from running_core import RunningCore

from player.vision.colour_table import load_colour_table
from player.vision.colours import DISPLAY_RGB, Colour
from player.vision.vision import Vision
from protocol.framing import Connection
from protocol.messages import (
    CameraImage,
    ClassifiedImage,
    Command,
    CrashReport,
    LinePercepts,
    Percepts,
    Regions,
    Subscribe,
)
from station.app import StationApp
from station.imaging import classified_rgb
from station.panels.vision import EGO_SIZE, MONITORS, OWN_STREAMS, SCALE, VisionPanel, egocentric_view
from station.vision_eval import Scene, SceneRenderer, look_at
from tests.rigs import viser_server
from tests.waiting import wait_for


@pytest.fixture(scope="module")
def seen():
    """Vision's output on a rendered frame with the ball, a beacon and lines in view."""
    robot = (-1.0, -1.2, -0.6)
    with SceneRenderer(seed=2) as renderer:
        rendered = renderer.render(Scene(robot, look_at(robot, (-0.45, -1.6, 0.04)), (-0.45, -1.6)))
    result = Vision(load_colour_table()).process(rendered.frame)
    kinds = {p.kind for p in result.percepts.objects}
    assert "ball" in kinds and result.lines.lines, "the scene shows a ball and lines"
    camera = CameraImage(rendered.frame.time, rendered.frame.frame, rendered.frame.image)
    return camera, result


@pytest.fixture()
def panel():
    asked: list[dict[str, float]] = []
    with viser_server() as server:
        yield VisionPanel(server, asked.append), asked


def feed(panel: VisionPanel, camera: CameraImage, result) -> None:  # noqa: ANN001
    for message in (camera, result.classified, result.regions, result.percepts, result.lines):
        panel.handle(message)
    panel.render()


def test_the_original_and_classified_monitors_are_on_at_start(panel, seen):
    vision, _ = panel
    assert [name for name in MONITORS if vision.on(name)] == ["original", "classified"]
    assert vision.wanted_streams() == {
        ClassifiedImage.TYPE: 10.0,
        Regions.TYPE: 0.0,
        Percepts.TYPE: 0.0,
        LinePercepts.TYPE: 0.0,
    }
    assert vision.images["original"].visible and vision.images["classified"].visible
    feed(vision, *seen)
    assert vision.drawn["original"] == 1 and vision.drawn["classified"] == 1
    assert vision.drawn["regions"] == vision.drawn["objects"] == vision.drawn["egocentric"] == 0


def test_monitors_are_off_until_switched_on_and_ask_only_for_their_streams(panel, seen):
    vision, asked = panel
    for name in MONITORS:
        vision.toggles[name].value = False
    assert vision.wanted_streams() == {s: 0.0 for s in OWN_STREAMS}
    feed(vision, *seen)
    assert sum(vision.drawn.values()) == 0, "monitors that are off draw nothing"
    vision.toggles["classified"].value = True
    assert asked[-1] == {ClassifiedImage.TYPE: 10.0, Regions.TYPE: 0.0, Percepts.TYPE: 0.0, LinePercepts.TYPE: 0.0}
    assert vision.images["classified"].visible and not vision.images["regions"].visible
    vision.toggles["egocentric"].value = True
    assert asked[-1] == {ClassifiedImage.TYPE: 10.0, Regions.TYPE: 0.0, Percepts.TYPE: 10.0, LinePercepts.TYPE: 10.0}
    vision.toggles["classified"].value = False
    vision.toggles["egocentric"].value = False
    assert asked[-1] == {s: 0.0 for s in OWN_STREAMS}, "off again: the player is asked for nothing"
    assert CameraImage.TYPE not in asked[-1], "the camera stream belongs to the page's camera panel"


def test_each_monitor_draws_its_phase_of_fig_3_1(panel, seen):
    vision, _ = panel
    camera, result = seen
    for toggle in vision.toggles.values():
        toggle.value = True
    feed(vision, camera, result)
    assert all(count == 1 for count in vision.drawn.values()), vision.drawn
    classified = vision.images["classified"].image
    assert classified.shape == (160 * SCALE, 208 * SCALE, 3)
    assert np.array_equal(classified, classified_rgb(result.classified.image, SCALE))
    regions = vision.images["regions"].image
    outlined = np.all(regions == 0, axis=2) & ~np.all(classified == 0, axis=2)
    assert outlined.sum() > 100, "the regions' octagons are drawn over the classified image"
    objects = vision.images["objects"].image
    assert objects.shape == classified.shape and (objects != vision.images["original"].image).any()
    ego = vision.images["egocentric"].image
    assert ego.shape == (EGO_SIZE, EGO_SIZE, 3)


def test_the_egocentric_view_puts_the_ball_where_vision_saw_it(seen):
    _, result = seen
    ball = next(p for p in result.percepts.objects if p.kind == "ball")
    img = egocentric_view(result.percepts, None)
    orange = np.all(img == DISPLAY_RGB[Colour.ORANGE], axis=2)
    vs, us = np.nonzero(orange)
    scale = (EGO_SIZE - 20) / 4.0  # px per metre (station.panels.vision.EGO_RANGE = 4 m)
    x, y = ball.distance * math.cos(ball.bearing), ball.distance * math.sin(ball.bearing)
    assert us.mean() == pytest.approx(EGO_SIZE // 2 - y * scale, abs=2)  # left is left
    assert vs.mean() == pytest.approx(EGO_SIZE - 10 - x * scale, abs=2)  # forward is up


@pytest.mark.timeout(240)
def test_switched_on_monitors_get_the_player_s_vision_and_switched_off_ones_cost_it_nothing():
    with RunningCore(seed=3) as running, StationApp("127.0.0.1", running.dock.port, port=0) as app:
        received: dict[str, int] = {s: 0 for s in OWN_STREAMS}

        def count(message) -> None:  # noqa: ANN001
            received[message.TYPE] += 1

        for stream in OWN_STREAMS:
            app.link.add_handler(stream, count)
        assert app.link.wait_connected(60.0)
        vision = app.ui.vision
        for name in MONITORS:  # the page opens with some on: switch all off to see that off costs nothing
            vision.toggles[name].value = False
        time.sleep(1.0)  # messages already on their way
        received.update({s: 0 for s in OWN_STREAMS})
        time.sleep(1.0)
        assert sum(received.values()) == 0, "nothing is sent for monitors that are off"
        vision.toggles["regions"].value = True
        vision.toggles["objects"].value = True
        wait_for(
            lambda: vision.drawn["regions"] >= 2 and vision.drawn["objects"] >= 2, 60.0, "regions and objects drawn"
        )
        assert received[ClassifiedImage.TYPE] and received[Regions.TYPE] and received[Percepts.TYPE]
        vision.toggles["regions"].value = False
        vision.toggles["objects"].value = False
        time.sleep(1.0)  # messages already on their way
        before = dict(received)
        time.sleep(2.0)
        assert received == before, "switched off: the player stops sending"
        assert running.core.frame is not None and running.core.crashes == 0


@pytest.mark.timeout(240)
def test_a_crash_in_vision_is_reported_and_the_core_carries_on():
    with RunningCore(seed=3) as running:
        conn = Connection.connect("127.0.0.1", running.dock.port)
        conn.client_handshake("station", "pytest")
        conn.send(Subscribe({CrashReport.TYPE: 100.0, Percepts.TYPE: 100.0}))
        conn.send(Command(1, "fault", {"module": "vision"}))
        got: list = []
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not (
            any(isinstance(m, CrashReport) for m in got) and sum(isinstance(m, Percepts) for m in got) >= 5
        ):
            try:
                got.append(conn.receive(timeout=0.5).message)
            except TimeoutError:
                pass
        conn.close()
        crashes = [m for m in got if isinstance(m, CrashReport)]
        assert len(crashes) == 1 and crashes[0].module == "vision" and "ModuleFault" in crashes[0].exception
        later = [m.frame for m in got if isinstance(m, Percepts) and m.frame > crashes[0].frame]
        assert later, "vision goes on after the crash"
