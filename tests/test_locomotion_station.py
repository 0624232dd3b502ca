"""The station's Walk tab against a real player process over TCP, and in a real browser."""

from __future__ import annotations

import threading

import pytest

from player.motion.walk_params import load_walk_params
from protocol.messages import GroundTruth
from station.app import StationApp
from station.link import PlayerLink
from station.player_process import PlayerProcess
from tests.plot_pixels import MIN_LINE_PIXELS, series_pixels
from tests.rigs import browser_page, needs_chromium, private_gc
from tests.waiting import wait_for

pytestmark = pytest.mark.timeout(180)


class Truth:
    """The latest ground truth a second station link receives."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.last: GroundTruth | None = None

    def __call__(self, message: GroundTruth) -> None:  # type: ignore[override]
        with self.lock:
            self.last = message

    def get(self) -> GroundTruth:
        with self.lock:
            assert self.last is not None, "no ground truth yet"
            return self.last


@pytest.fixture(scope="module")
def rig():
    """A real player (no camera, real time), a station on it, and a second link that watches the truth."""
    player = PlayerProcess(0, seed=3, extra=[*private_gc(), "--no-camera"], quiet=True).start()
    try:
        port = player.wait_listening(60.0)
        truth = Truth()
        watcher = PlayerLink("127.0.0.1", port, streams={"ground_truth": 30.0}, name="watcher")
        watcher.add_handler("ground_truth", truth)
        watcher.start()
        with StationApp("127.0.0.1", port, port=0) as app:
            panel = app.ui.locomotion
            wait_for(lambda: panel.action_buttons, 30.0, "special-action buttons from the Welcome")
            wait_for(lambda: truth.last is not None, 30.0, "ground truth")
            wait_for(app.ui.locomotion.params_read.is_set, 30.0, "the player's walk parameters in the panel")
            yield app, watcher, truth
        watcher.stop()
    finally:
        player.stop()


def test_the_welcome_names_every_special_action_and_the_panel_has_a_button_for_each(rig):
    app, watcher, _ = rig
    welcome = watcher.state.welcome
    assert welcome is not None
    assert {"stand", "sit", "kick_forward", "get_up_left", "get_up_right"} <= set(welcome.special_actions)
    assert tuple(app.ui.locomotion.action_buttons) == welcome.special_actions
    result = watcher.command("list_actions")
    assert result.ok and set(result.value) == set(welcome.special_actions)


def test_parameter_changes_from_the_panel_reach_the_player(rig, tmp_path):
    app, watcher, _ = rig
    panel = app.ui.locomotion
    panel.numbers["pStep"].value = 30
    panel.gait.value = "pace"
    panel.apply()
    values = watcher.command("get_walk_params").value["values"]
    assert values["pStep"] == 30 and values["gait"] == "pace", panel.feedback
    panel.path.value = str(tmp_path / "mine.toml")
    panel.save_to_file()
    assert "save_walk_params: ok" in panel.feedback
    assert load_walk_params(tmp_path / "mine.toml").pStep == 30
    refused = watcher.command("set_walk_params", {"pStep": 500})
    assert not refused.ok and "pStep" in refused.text and "16..120" in refused.text
    assert not watcher.command("walk", {"forward": "fast"}).ok
    assert not watcher.command("special_action", {"name": "moonwalk"}).ok
    panel.reset_params()
    assert watcher.command("get_walk_params").value["values"]["gait"] == load_walk_params().gait
    assert panel.gait.value == load_walk_params().gait, "the panel shows the player's values again"


def test_the_forward_slider_walks_the_robot(rig):
    app, watcher, truth = rig
    panel = app.ui.locomotion
    start = truth.get().robot
    panel.forward.value = 0.15  # sends walk {forward: 0.15}
    try:
        wait_for(lambda: truth.get().robot.x - start.x > 0.15, 20.0, "the robot walking forward")
    finally:
        panel.stop_walking()
        watcher.command("release_motion")
    assert panel.forward.value == 0.0 and "walk: ok" in panel.feedback


@needs_chromium
def test_pressing_a_special_action_button_in_the_browser_changes_the_robot(rig):
    app, watcher, truth = rig
    assert truth.get().robot_pitch > 0.1, "standing, nose down"
    try:
        with browser_page(app.url, height=1000) as page:
            page.get_by_text("Walk", exact=True).first.wait_for(timeout=30_000)
            page.get_by_text("Walk", exact=True).first.click()
            button = page.get_by_role("button", name="sit", exact=True)
            button.wait_for(timeout=30_000)
            button.click()
            wait_for(lambda: truth.get().robot_pitch < -0.2, 15.0, "the robot sitting (nose up)")
    finally:
        watcher.command("release_motion")


@needs_chromium
def test_the_walk_tab_plots_draw_the_samples_that_arrive_after_the_page_opened(rig):
    _, watcher, _ = rig
    station = StationApp("127.0.0.1", watcher.port, port=0)  # not started yet: no samples until the page is open
    try:
        with browser_page(station.url, height=1000) as page:
            page.get_by_text("Walk", exact=True).first.click(timeout=30_000)
            # Standing, the speeds lie on one another about 0: turn is drawn last, on top. The knee: its own curve.
            plots = {"speed: forward": "#d62728", "joint angles": "#d62728"}
            for title in plots:
                page.locator(".u-title", has_text=title).wait_for(timeout=20_000)
            station.start()
            for title, colour in plots.items():
                wait_for(
                    lambda t=title, c=colour: series_pixels(page, t, c) >= MIN_LINE_PIXELS,
                    20.0,
                    f"a line on the '{title}' plot's canvas",
                )
    finally:
        station.stop()
