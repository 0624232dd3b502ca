"""The station's localization view: fed with messages as a replay feeds it, and against a real player whose
localizer it switches from the dropdown."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from protocol.messages import Environment, EnvironmentObject, GroundTruth, Particles, Pose2D, PoseEstimate
from station.app import StationApp
from station.panels.localization import RING_SURE, RING_UNSURE, LocalizationView
from station.player_process import PlayerProcess
from tests.rigs import private_gc
from tests.waiting import wait_for

pytestmark = pytest.mark.timeout(120)


def test_the_view_draws_the_estimate_me_objects_and_particles(server):
    view = LocalizationView(server, command=None, root="/test/localization")
    assert view.dropdown.disabled  # a replay cannot switch the player's localizer
    estimate = PoseEstimate(1.0, 0.5, -0.25, math.pi / 2, 0.5, "srl")
    beacon = EnvironmentObject("beacon", "yellow-left", 2.0, 0.0, 0.9, 20, 0.1)  # 2 m straight ahead
    ball = EnvironmentObject("ball", "ball", 1.0, math.pi / 2, 0.8, 5, 0.0, (0.1, 0.0))  # 1 m to the left
    particles = Particles(1.0, "srl", np.array([0.4, 0.6], np.float32), np.array([-0.2, -0.3], np.float32),
                          np.zeros(2, np.float32), np.full(2, 0.5, np.float32))
    truth = GroundTruth(1.0, Pose2D(0.5, -0.15, math.pi / 2), 0.12, 0.0, 0.0, (0.0, 0.0, 0.04), (0.0, 0.0, 0.0))
    for m in (truth, estimate, Environment(1.0, 30, (beacon, ball)), particles):
        view.handle(m)
    view.render()
    assert view.pose.visible and view.pose.position == pytest.approx((0.5, -0.25, 0.0))
    radius = float(np.linalg.norm(view.ring.points[0, 0, :2]))
    assert radius == pytest.approx((RING_SURE + RING_UNSURE) / 2, abs=0.011)  # confidence 0.5: half way
    # ME objects are placed from the estimate: facing +y, "ahead" is +y and "left" is -x.
    assert view.objects.visible
    assert view.objects.points[:, :2] == pytest.approx(np.array([[0.5, 1.75], [-0.5, -0.25]]), abs=1e-5)
    assert tuple(view.objects.colors[1]) == (255, 110, 0) and tuple(view.objects.colors[0]) != (255, 110, 0)
    assert view.particles.visible and view.particles.points.shape == (2, 3)
    assert "SRL" in view.text and "confidence 0.50" in view.text and "error 0.10 m" in view.text
    view.handle(PoseEstimate(2.0, 0.5, -0.25, math.pi / 2, 1.0, "sloc"))
    view.render()
    assert not view.particles.visible  # S-Loc has no particles
    assert float(np.linalg.norm(view.ring.points[0, 0, :2])) == pytest.approx(RING_SURE, abs=0.011)
    assert view.dropdown.value == "sloc"  # follows the player's localizer


def test_the_estimate_of_a_sky_blue_defender_is_drawn_turned_onto_the_field(server):
    """The player estimates in its own frame (it names it); the field and the truth are in the yellow-defending
    team's frame: the estimate, ME's objects and the particles are turned half a turn, and the error is 0."""
    view = LocalizationView(server, command=None, root="/test/sky_blue")
    # Where the truth says: (1, 0.5) facing -x on the field is (-1, -0.5) facing +x for the sky-blue team.
    truth = GroundTruth(1.0, Pose2D(1.0, 0.5, math.pi), 0.12, 0.0, 0.0, (0.0, 0.0, 0.04), (0.0, 0.0, 0.0))
    estimate = PoseEstimate(1.0, -1.0, -0.5, 0.0, 1.0, "mcl", "skyblue")
    goal = EnvironmentObject("goal", "yellow", 3.7, 0.0, 0.9, 20, 0.1)  # the goal it attacks, straight ahead
    particles = Particles(1.0, "mcl", np.array([-1.0, -0.9], np.float32), np.array([-0.5, -0.4], np.float32),
                          np.zeros(2, np.float32), np.full(2, 0.5, np.float32), "skyblue")
    for m in (truth, estimate, Environment(1.0, 30, (goal,)), particles):
        view.handle(m)
    view.render()
    assert view.pose.position == pytest.approx((1.0, 0.5, 0.0))
    # viser keeps points as float16: to within about a millimetre.
    assert view.objects.points[0, :2] == pytest.approx(np.array([-2.7, 0.5]), abs=3e-3)  # towards the yellow goal
    assert view.particles.points[:, :2] == pytest.approx(np.array([[1.0, 0.5], [0.9, 0.4]]), abs=3e-3)
    assert "error 0.00 m, 0\u00b0" in view.text and "defending skyblue" in view.text
    assert "x -1.00 m" in view.text  # the line says the estimate as the player does
    view.handle(PoseEstimate(2.0, -1.0, -0.5, 0.0, 1.0, "sloc"))  # an old log's estimate: no field, yellow
    view.render()
    assert view.pose.position == pytest.approx((-1.0, -0.5, 0.0)) and "defending" not in view.text


def shown_error(text: str) -> float:
    """The position error (m) the estimate line shows."""
    return float(text.split("error ")[1].split(" m")[0])


@pytest.fixture
def player():
    proc = PlayerProcess(0, seed=2, extra=["--no-camera", "--sim-percepts", *private_gc()], quiet=True).start()
    proc.wait_listening(60)
    yield proc
    proc.stop()


def test_the_station_switches_the_players_localizer_from_the_dropdown(player):
    with StationApp("127.0.0.1", player.port, port=0) as app:
        view = app.ui.localization
        wait_for(lambda: "S-Loc on My Environment" in view.text, 30.0, "S-Loc's estimate shown")
        wait_for(lambda: view.objects.visible, 10.0, "My Environment's objects shown")
        assert not view.particles.visible
        view.dropdown.value = "mcl"  # as a user would: on_update sends set_localizer
        assert "set_localizer: ok" in view._feedback.content
        wait_for(lambda: "MCL" in view.text, 10.0, "MCL's estimate shown")
        wait_for(lambda: view.particles.visible, 10.0, "MCL's particles shown")
        # MCL starts from S-Loc's estimate, its particles spread by S-Loc's doubt, and settles on the truth.
        wait_for(lambda: "error" in view.text and shown_error(view.text) < 0.3, 15.0, "MCL within 0.3 m of the truth")
        view.dropdown.value = "srl"
        wait_for(lambda: "SRL" in view.text, 10.0, "SRL's estimate shown")


def test_the_station_shows_a_sky_blue_defender_where_the_truth_is():
    """A real player `--defend skyblue` (estimating in its own frame) and the station: drawn on the truth."""
    proc = PlayerProcess(0, seed=2, extra=["--no-camera", "--sim-percepts", "--defend", "skyblue", *private_gc()],
                         quiet=True).start()
    try:
        proc.wait_listening(60)
        with StationApp("127.0.0.1", proc.port, port=0) as app:
            view = app.ui.localization
            wait_for(lambda: "defending skyblue" in view.text and "error" in view.text and shown_error(view.text) < 0.2,
                     30.0, "the sky-blue defender's estimate within 0.2 m of the truth")
            truth = app.ui.field.robot.position
            assert math.hypot(view.pose.position[0] - truth[0], view.pose.position[1] - truth[1]) < 0.2
            assert float(re.search(r": x ([-+.\d]+) m", view.text).group(1)) > 0.5  # its own frame: at +1 m
    finally:
        proc.stop()
