"""The match station in a real browser (Playwright driving the system Chromium), on a live 2-vs-2 match of real
processes: `cerberus match --station-port 0` (the world, four players on their cameras, the officials, the
station). A robot is picked from the dropdown, by a click on it in the 3D view and by its button under the team
table, and its camera is shown; the match is recorded from the page, and the recording replays."""

from __future__ import annotations

import io
import signal
import time

import cv2
import numpy as np
import pytest
from PIL import Image

from protocol.log_reader import LogReader
from protocol.messages import MatchState, PlannerState, WorldTruth
from station.match_replay import player_log
from station.match_station import RECORDING_ID, MatchStationApp
from station.panels.connection import ELEMENT_ID as CONNECTION_ID
from station.panels.match import GAME_ID, TEAM_COLOURS, TEAM_ID
from tests.rigs import browser_page, needs_chromium
from tests.world_rig import Daemon

CAMERA_IMG = "img[src^='blob:']"  # viser shows GUI images as blob: URLs
WIDE = 2000  # px, a page wide enough for the 3D view to hold the whole field beside the two panels
BANNER = f"document.getElementById('{CONNECTION_ID}').innerText"
RECORDED_PLAY = 5  # s of play recorded from the page: 150 world frames (the states come at wall-clock rates)

pytestmark = [pytest.mark.timeout(420), needs_chromium]


@pytest.fixture(scope="module")
def record_into(tmp_path_factory):
    """Where the match's recordings started from the page go."""
    return tmp_path_factory.mktemp("recordings")


@pytest.fixture(scope="module")
def match(record_into):
    # Cameras on (each player's vision), so that a robot in detail has an image; team numbers of no other test.
    daemon = Daemon(
        "-m", "station.cli", "match", "--players", "2", "--red", "cerberus", "--blue", "cerberus",
        "--percepts", "camera", "--half", "120", "--ready-time", "5", "--station-port", "0",
        "--red-team", "71", "--blue-team", "72", "--record-into", str(record_into),
    )  # fmt: skip
    try:
        url = daemon.wait_line(r"station: (http://\S+)", timeout=180).group(1)
        yield url
    finally:
        daemon.process.send_signal(signal.SIGINT)  # the runner stops every process it started
        try:
            daemon.process.wait(30)
        except Exception:
            daemon.process.kill()


@pytest.fixture(scope="module")
def page(match):
    with browser_page(match, height=1000) as page:
        yield page


def pick(page, name: str, dropdown: str = "Robot in detail", exact: bool = True) -> None:
    """Choose `name` in `dropdown`, as a user does."""
    box = page.get_by_text(dropdown, exact=True).locator("xpath=ancestor::*[.//input][1]").locator("input").first
    box.click()
    page.get_by_role("option", name=name, exact=exact).click()


def shows(page, selector: str, text: str, within: float) -> bool:
    """Whether the element `selector` shows `text` within `within` s."""
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        if text in page.locator(selector).first.inner_text():
            return True
        time.sleep(0.2)
    return False


def new_images(page, before: set[str], count: int, within: float) -> set[str]:
    """Camera image sources not in `before`, waiting up to `within` s for `count` of them."""
    camera = page.locator(CAMERA_IMG)
    seen: set[str] = set()
    deadline = time.monotonic() + within
    while len(seen) < count and time.monotonic() < deadline:
        if camera.count():
            src = camera.first.get_attribute("src")
            if src and src not in before:
                seen.add(src)
        time.sleep(0.1)
    return seen


def view_canvas(page):
    """The 3D view's canvas (the largest on the page: plots draw on canvases too)."""
    canvases = page.locator("canvas")
    areas = []
    for k in range(canvases.count()):
        box = canvases.nth(k).bounding_box()
        areas.append((box["width"] * box["height"] if box else 0.0, k))
    return canvases.nth(max(areas)[1])


def colour_mask(shot: np.ndarray, colour: tuple[int, int, int]) -> np.ndarray:
    """Pixels of `shot` (H x W x 3) of `colour`'s hue, whatever the shading."""
    target = np.asarray(colour, np.float32) / np.linalg.norm(colour)
    norm = np.linalg.norm(shot, axis=2)
    return ((shot @ target) / np.maximum(norm, 1.0) > 0.985) & (norm > 60.0)


def view_shot(page) -> tuple[np.ndarray, dict[str, float]]:
    """A screenshot of the 3D view (H x W x 3, float) and where the view is on the page."""
    canvas = view_canvas(page)
    box = canvas.bounding_box()
    return np.asarray(Image.open(io.BytesIO(canvas.screenshot())).convert("RGB"), np.float32), box


def colour_pixels(page, colour: tuple[int, int, int]) -> int:
    """How many pixels of the 3D view are of `colour`'s hue."""
    return int(colour_mask(view_shot(page)[0], colour).sum())


CLICK_TRIES = 10  # clicks on a red robot before the test gives up
PICK_WAIT = 4.0  # s a click is given to turn the dropdown to the robot clicked


def picks_red(page, within: float) -> bool:
    """Whether the dropdown names a red robot within `within` s (the pick's link follows; wait_linked waits)."""
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        if picked(page).startswith("red "):
            return True
        time.sleep(0.2)
    return False


def click_colour(page, colour: tuple[int, int, int], within: float = 30.0, skip: int = 0) -> bool:
    """Click the middle of the largest patch of `colour` drawn in the 3D view (as a user clicks a robot of that
    team colour), waiting up to `within` s for it; whether one was found. A patch under an overlay (viser's
    logo has a blue of its own) is not the view's. `skip`: pass over that many of the largest patches first, as
    a user tries another robot (one behind a goal's frame takes no click: the frame is hit first), wrapping
    round when there are fewer."""
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        shot, box = view_shot(page)
        mask = colour_mask(shot, colour)
        # The body, not the thin heading arrow: pixels whose 4 neighbours are alike too.
        core = np.zeros_like(mask)
        core[1:-1, 1:-1] = mask[1:-1, 1:-1] & mask[:-2, 1:-1] & mask[2:, 1:-1] & mask[1:-1, :-2] & mask[1:-1, 2:]
        count, labels, stats, _ = cv2.connectedComponentsWithStats(core.astype(np.uint8))
        scale = box["width"] / shot.shape[1]  # screenshot pixels to CSS pixels
        patches = sorted(range(1, count), key=lambda k: -stats[k, cv2.CC_STAT_AREA])
        if patches:
            first = skip % len(patches)
            patches = patches[first:] + patches[:first]
        for label in patches:
            rows, cols = np.nonzero(labels == label)
            nearest = np.argmin((rows - np.median(rows)) ** 2 + (cols - np.median(cols)) ** 2)
            x, y = cols[nearest] * scale, rows[nearest] * scale
            on_view = page.evaluate(
                "([x, y]) => document.elementFromPoint(x, y)?.tagName === 'CANVAS'", [box["x"] + x, box["y"] + y]
            )
            if on_view:
                view_canvas(page).click(position={"x": x, "y": y})
                return True
        time.sleep(0.5)
    return False


def wait_linked(page, robot: str) -> None:
    """Wait until the tabs show `robot`, linked."""
    page.wait_for_function(f"{BANNER}.includes('\u25cf connected') && {BANNER}.includes('{robot}')", timeout=60_000)


def picked(page) -> str:
    """The robot the dropdown names."""
    box = page.get_by_text("Robot in detail", exact=True).locator("xpath=ancestor::*[.//input][1]").locator("input")
    return box.first.input_value()


ROBOTS = ("red 1", "red 2", "blue 1", "blue 2")


def test_the_page_shows_the_score_and_the_four_robots_with_their_roles(page):
    page.locator(f"#{GAME_ID}").wait_for(timeout=60_000)
    assert "red 0 : 0 blue" in page.locator(f"#{GAME_ID}-score").inner_text()
    # Roles come from the robots' team messages: once their players run (kernels compiled, the game READY).
    page.wait_for_function(
        f"(() => {{ const t = document.getElementById('{TEAM_ID}'); return t && "
        f"{list(ROBOTS)}.every(r => t.innerText.split('\\n').some(l => l.includes(r) && "
        "/goalie|attacker|defender|supporter/.test(l))); })()",
        timeout=240_000,
    )
    lines = page.locator(f"#{TEAM_ID}").inner_text().splitlines()
    rows = [line for line in lines if any(robot in line for robot in ROBOTS)]
    assert len(rows) == 4


def test_a_picked_robot_shows_its_camera_and_picking_another_changes_it(page):
    page.locator(f"#{TEAM_ID}").wait_for(timeout=60_000)
    pick(page, "red 1")
    wait_linked(page, "red 1")
    assert "player 71-1" in page.locator(f"#{CONNECTION_ID}").inner_text()
    red = new_images(page, set(), 3, 120.0)
    assert len(red) >= 3, "red 1's camera streams"

    pick(page, "blue 1")
    wait_linked(page, "blue 1")
    assert "player 72-1" in page.locator(f"#{CONNECTION_ID}").inner_text()
    blue = new_images(page, red, 3, 120.0)
    assert len(blue) >= 3, "the camera now shows blue 1's images"
    assert "<b>blue 1</b>" in page.locator(f"#{TEAM_ID}").inner_html(), "the team table marks the robot picked"


def test_a_robot_clicked_on_the_field_is_picked_and_the_camera_shows_it(page):
    page.locator(f"#{TEAM_ID}").wait_for(timeout=60_000)
    pick(page, "blue 1")
    wait_linked(page, "blue 1")
    blue = new_images(page, set(), 2, 120.0)
    page.set_viewport_size({"width": WIDE, "height": 1000})  # the whole field in the 3D view
    try:
        # The robot walks (a click may land where it was), or stands behind a goal's frame: try again, soon, as a
        # user does (in the whole suite, 4 tries of 10 s once all missed: the dropdown stayed at blue 1).
        for attempt in range(CLICK_TRIES):
            assert click_colour(page, TEAM_COLOURS["red"], skip=attempt), "the red robots are drawn in the 3D view"
            if picks_red(page, PICK_WAIT):
                break
        robot = picked(page)
        assert robot in ("red 1", "red 2"), "the click picks a red robot, and the dropdown follows it"
        wait_linked(page, robot)
        assert len(new_images(page, blue, 3, 120.0)) >= 3, f"the camera now shows {robot}'s images"
    finally:
        page.set_viewport_size({"width": 1400, "height": 1000})


def test_a_robots_button_under_the_team_table_picks_it(page):
    page.locator(f"#{TEAM_ID}").wait_for(timeout=60_000)
    pick(page, "red 1")
    wait_linked(page, "red 1")
    page.get_by_role("button", name="blue 1", exact=True).click()
    wait_linked(page, "blue 1")
    assert picked(page) == "blue 1", "the dropdown follows the button"
    # The table is redrawn with the next MatchState (twice a second), not at the click.
    page.wait_for_function(f"document.getElementById('{TEAM_ID}').innerHTML.includes('<b>blue 1</b>')", timeout=30_000)


def test_the_match_recorded_from_the_page_replays(page, record_into):
    page.locator(f"#{TEAM_ID}").wait_for(timeout=60_000)
    page.get_by_role("button", name="Start match recording", exact=True).click()
    assert shows(page, f"#{RECORDING_ID}", f"into {record_into}/match-", 30.0), "the page says where it records"
    # Played, not a wall-clock wait: a loaded machine plays slower than real time (the counts below are of play).
    played = f"document.getElementById('{RECORDING_ID}').innerText.match(/(\\d+) s of play so far/)"
    page.wait_for_function(f"({played} || [0, 0])[1] >= {RECORDED_PLAY}", timeout=180_000)
    page.get_by_role("button", name="Stop match recording", exact=True).click()
    assert shows(page, f"#{RECORDING_ID}", "recorded", 60.0)
    (directory,) = record_into.iterdir()
    assert f"--replay-match {directory}" in page.locator(f"#{RECORDING_ID}").inner_text()
    with LogReader(directory / "world.mcap") as world:
        assert world.positions(WorldTruth.TYPE).size > 30 and world.positions(MatchState.TYPE).size > 3
    for robot in (("red", 1), ("red", 2), ("blue", 1), ("blue", 2)):
        with LogReader(player_log(directory, *robot)) as log:
            assert log.positions(PlannerState.TYPE).size > 3, f"{robot}'s log holds its planner's states"
    with MatchStationApp(None, port=0, replay=directory) as app:  # it replays
        app.pick.value = "red 1"
        assert app.ui.tools.replay.reader is not None, "red 1's log opens at the match's time"
