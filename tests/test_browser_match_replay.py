"""A recorded match in a real browser (Playwright driving the system Chromium): the match station's replay of a
recording written as `cerberus match --record` writes it, with seeks to a goal and to a penalty, and the team ball
of the robot picked drawn on the field."""

from __future__ import annotations

import time

import pytest

from station.match_station import MatchStationApp
from station.panels.field import COLOURS
from station.panels.match import BELIEFS_ID, GAME_ID, TEAM_BALL_COLOUR
from tests.rigs import browser_page, needs_chromium
from tests.test_browser_match import colour_pixels, pick, shows
from tests.test_station_match import TEAM_BALL_RECORDED, record_match

pytestmark = [pytest.mark.timeout(180), needs_chromium]
CARPET_PIXELS = 20_000  # px of the carpet's green in the 3D view: the field is drawn (the page is 2000 x 1000 px)


def test_a_recorded_match_replays_with_seeks_to_a_goal_and_a_penalty(tmp_path):
    record_match(tmp_path)
    with MatchStationApp(None, port=0, replay=tmp_path) as app, browser_page(app.url, height=1000) as page:
        page.locator(f"#{GAME_ID}").wait_for(timeout=60_000)
        assert "red 0 : 0 blue" in page.locator(f"#{GAME_ID}-score").inner_text()
        pick(page, "goal: red scores", dropdown="Event", exact=False)
        assert shows(page, f"#{GAME_ID}", "red 1 : 0 blue", 30.0), "the goal's moment: the score after it"
        pick(page, "penalty: blue 1", dropdown="Event", exact=False)
        assert shows(page, f"#{GAME_ID}", "player pushing", 30.0), "the penalty's moment: blue 1 penalised"
        assert app.match_replay is not None and app.match_replay.time == pytest.approx(7.0, abs=0.05)


def test_the_picked_robots_team_ball_is_drawn_on_the_field(tmp_path):
    record_match(tmp_path)
    with MatchStationApp(None, port=0, replay=tmp_path) as app, browser_page(app.url, height=1000) as page:
        page.set_viewport_size({"width": 2000, "height": 1000})  # the whole field in the 3D view
        page.locator(f"#{GAME_ID}").wait_for(timeout=60_000)
        assert drawn(page, COLOURS["carpet"], CARPET_PIXELS, 60.0) >= CARPET_PIXELS, "the field is drawn"
        before = colour_pixels(page, TEAM_BALL_COLOUR)
        page.get_by_role("button", name="red 1", exact=True).click()  # its button under the team table
        x, y = TEAM_BALL_RECORDED
        assert shows(page, f"#{BELIEFS_ID}", f"team ball ({x:+.2f}, {y:+.2f}) m from 1 mate(s)", 30.0)
        ring = drawn(page, TEAM_BALL_COLOUR, before + 20, 30.0)
        assert ring >= before + 20, "a magenta ring is drawn in the 3D view"


def drawn(page, colour: tuple[int, int, int], pixels: int, within: float) -> int:
    """The 3D view's pixels of `colour`'s hue, once there are `pixels` of them or `within` s have passed."""
    deadline = time.monotonic() + within
    while (count := colour_pixels(page, colour)) < pixels and time.monotonic() < deadline:
        page.wait_for_timeout(500)
    return count
