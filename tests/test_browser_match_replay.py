"""A recorded match in a real browser (Playwright driving the system Chromium): the match station's replay of a
recording written as `cerberus match --record` writes it, with seeks to a goal and to a penalty."""

from __future__ import annotations

import pytest

from station.match_station import MatchStationApp
from station.panels.match import GAME_ID
from tests.rigs import browser_page, needs_chromium
from tests.test_browser_match import pick, shows
from tests.test_station_match import record_match

pytestmark = [pytest.mark.timeout(180), needs_chromium]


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
