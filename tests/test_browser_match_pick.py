"""Picking a robot in a real browser (Playwright driving the system Chromium): clicked on the 3D field, and by its
button under the team table; the dropdown follows. A match station in process on a real world (two robots, no
players: the pick says their docks are not known) and a real officials' feed."""

from __future__ import annotations

import threading
import time

import pytest

from sim.arena import ArenaConfig
from sim.server import WorldOptions
from station.match.game_controller import GameController, GameSettings
from station.match.match_feed import MatchFeed
from station.match_station import MatchStationApp
from station.panels.match import TEAM_COLOURS, TEAM_ID
from tests.rigs import browser_page, needs_chromium
from tests.test_browser_match import click_colour
from tests.world_rig import RunningWorld

pytestmark = [pytest.mark.timeout(180), needs_chromium]
WIDE = 2000  # px, a page wide enough for the 3D view to hold the whole field beside the two panels


def wait_until(condition, within: float) -> bool:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.1)
    return condition()


def test_a_robot_clicked_on_the_field_or_by_its_team_panel_button_is_picked():
    options = WorldOptions(percepts="model", wait_players=0)
    gc = GameController(GameSettings(players=1, half=60.0))
    gc.start(0.0)
    stop = threading.Event()
    with RunningWorld(ArenaConfig(red=1, blue=1, camera=False), options) as world, MatchFeed().start() as feed:

        def officials() -> None:  # the runner's loop: MatchState twice a second
            while not stop.wait(0.5):
                feed.publish(feed.state(1.0, gc, [], {("red", 1): "", ("blue", 1): ""}, lambda colour, number: 0))

        thread = threading.Thread(target=officials, daemon=True)
        thread.start()
        try:
            with MatchStationApp(("127.0.0.1", world.server.station_port), ("127.0.0.1", feed.port), port=0) as app:
                assert wait_until(lambda: len(app.robots.robots) == 2 and len(app.pick.options) == 3, 30.0)
                for colour, x in (("red", -1.0), ("blue", 1.0)):  # in the middle of the view
                    placed = app.world_command("place_robot", colour=colour, number=1, x=x, y=0.3, theta=0.0)
                    assert placed is not None and placed.ok
                paused = app.world_command("pause")  # still robots: the click lands where they are drawn
                assert paused is not None and paused.ok
                with browser_page(app.url, height=1000) as page:
                    page.set_viewport_size({"width": WIDE, "height": 1000})
                    page.locator(f"#{TEAM_ID}").wait_for(timeout=60_000)
                    assert click_colour(page, TEAM_COLOURS["blue"]), "blue 1 is drawn in the 3D view"
                    assert wait_until(lambda: app.selected == ("blue", 1), 10.0), "the click on blue 1 picks it"
                    assert app.pick.value == "blue 1", "the dropdown follows"
                    assert wait_until(lambda: "<b>blue 1</b>" in app.team.content, 5.0)
                    page.get_by_role("button", name="red 1", exact=True).click()  # its button under the table
                    assert wait_until(lambda: app.selected == ("red", 1), 10.0), "the button picks red 1"
                    assert app.pick.value == "red 1"
                    assert "red 1: its dock is not known yet" in app.ui.connection.content
        finally:
            stop.set()
            thread.join(2.0)
