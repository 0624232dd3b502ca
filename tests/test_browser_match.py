"""The match station in a real browser (Playwright driving the system Chromium), on a live 1-vs-1 match of real
processes: `cerberus match --station-port 0` (the world, two players on their cameras, the officials, the
station)."""

from __future__ import annotations

import io
import signal
import time

import cv2
import numpy as np
import pytest
from PIL import Image

from station.panels.connection import ELEMENT_ID as CONNECTION_ID
from station.panels.match import GAME_ID, TEAM_ID
from tests.rigs import browser_page, needs_chromium
from tests.world_rig import Daemon

CAMERA_IMG = "img[src^='blob:']"  # viser shows GUI images as blob: URLs

pytestmark = [pytest.mark.timeout(420), needs_chromium]


@pytest.fixture(scope="module")
def match():
    # Cameras on (each player's vision), so that a robot in detail has an image; team numbers of no other test.
    daemon = Daemon(
        "-m", "station.cli", "match", "--players", "1", "--red", "cerberus", "--blue", "cerberus",
        "--percepts", "camera", "--half", "120", "--ready-time", "5", "--station-port", "0",
        "--red-team", "71", "--blue-team", "72",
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


def click_colour(page, colour: tuple[int, int, int], within: float = 30.0) -> bool:
    """Click the middle of the largest patch of `colour` drawn in the 3D view (as a user clicks a robot of that
    team colour), waiting up to `within` s for it; whether one was found. A patch under an overlay (viser's
    logo has a blue of its own) is not the view's."""
    canvas = view_canvas(page)
    target = np.asarray(colour, np.float32) / np.linalg.norm(colour)
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        box = canvas.bounding_box()
        shot = np.asarray(Image.open(io.BytesIO(canvas.screenshot())).convert("RGB"), np.float32)
        norm = np.linalg.norm(shot, axis=2)
        mask = ((shot @ target) / np.maximum(norm, 1.0) > 0.985) & (norm > 60.0)  # the hue, whatever the shading
        # The body, not the thin heading arrow: pixels whose 4 neighbours are alike too.
        core = np.zeros_like(mask)
        core[1:-1, 1:-1] = mask[1:-1, 1:-1] & mask[:-2, 1:-1] & mask[2:, 1:-1] & mask[1:-1, :-2] & mask[1:-1, 2:]
        count, labels, stats, _ = cv2.connectedComponentsWithStats(core.astype(np.uint8))
        scale = box["width"] / shot.shape[1]  # screenshot pixels to CSS pixels
        for label in sorted(range(1, count), key=lambda k: -stats[k, cv2.CC_STAT_AREA]):
            rows, cols = np.nonzero(labels == label)
            nearest = np.argmin((rows - np.median(rows)) ** 2 + (cols - np.median(cols)) ** 2)
            x, y = cols[nearest] * scale, rows[nearest] * scale
            on_view = page.evaluate(
                "([x, y]) => document.elementFromPoint(x, y)?.tagName === 'CANVAS'", [box["x"] + x, box["y"] + y]
            )
            if on_view:
                canvas.click(position={"x": x, "y": y})
                return True
        time.sleep(0.5)
    return False


def test_the_page_shows_the_score_and_both_robots_with_their_roles(page):
    page.locator(f"#{GAME_ID}").wait_for(timeout=60_000)
    assert "red 0 : 0 blue" in page.locator(f"#{GAME_ID}-score").inner_text()
    # Roles come from the robots' team messages: once their players run (kernels compiled, the game READY).
    page.wait_for_function(
        f"(() => {{ const t = document.getElementById('{TEAM_ID}'); return t && "
        "['red 1', 'blue 1'].every(r => t.innerText.split('\\n').some(l => l.includes(r) && "
        "/goalie|attacker|defender|supporter/.test(l))); })()",
        timeout=240_000,
    )
    lines = page.locator(f"#{TEAM_ID}").inner_text().splitlines()
    rows = [line for line in lines if "red 1" in line or "blue 1" in line]
    assert len(rows) == 2


def test_a_picked_robot_shows_its_camera_and_picking_another_changes_it(page):
    page.locator(f"#{TEAM_ID}").wait_for(timeout=60_000)
    pick(page, "red 1")
    banner = f"document.getElementById('{CONNECTION_ID}').innerText"
    page.wait_for_function(f"{banner}.includes('\u25cf connected') && {banner}.includes('red 1')", timeout=60_000)
    assert "player 71-1" in page.locator(f"#{CONNECTION_ID}").inner_text()
    red = new_images(page, set(), 3, 120.0)
    assert len(red) >= 3, "red 1's camera streams"

    pick(page, "blue 1")
    page.wait_for_function(f"{banner}.includes('\u25cf connected') && {banner}.includes('blue 1')", timeout=60_000)
    assert "player 72-1" in page.locator(f"#{CONNECTION_ID}").inner_text()
    blue = new_images(page, red, 3, 120.0)
    assert len(blue) >= 3, "the camera now shows blue 1's images"
    assert "<b>blue 1</b>" in page.locator(f"#{TEAM_ID}").inner_html(), "the team table marks the robot picked"
