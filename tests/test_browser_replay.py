"""The replay in a real browser (Playwright driving the system Chromium): play, pause and step one frame."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from protocol.log_writer import LogWriter
from protocol.messages import CameraImage, Odometry, Pose2D
from protocol.robot import CAMERA_HEIGHT, CAMERA_WIDTH
from station.app import StationApp
from station.panels.replay import ELEMENT_ID, PAUSE, PLAY, STEP_BACK, STEP_FORWARD
from tests.rigs import browser_page, needs_chromium

pytestmark = [pytest.mark.timeout(120), needs_chromium]
FRAMES = 300  # 10 s at 30 Hz


@pytest.fixture(scope="module")
def station(tmp_path_factory):
    path = tmp_path_factory.mktemp("logs") / "replay.mcap"
    with LogWriter(path) as writer:
        for k in range(FRAMES):
            image = np.full((CAMERA_HEIGHT, CAMERA_WIDTH, 3), (k % 200 + 20, 128, 128), np.uint8)
            writer.write(CameraImage(k / 30, k + 1000, image))
            writer.write(Odometry(k / 30, Pose2D(0.01 * k, 0.0, 0.0)))
    with StationApp(None, port=0, replay=path) as app:
        yield app


@pytest.fixture(scope="module")
def page(station):
    with browser_page(station.url, height=1000) as page:
        page.locator(f"#{ELEMENT_ID}").wait_for(timeout=30_000)
        yield page


def shown(page) -> tuple[str, int]:
    """(the replay's state word, the camera frame number) as the page shows them."""
    text = page.locator(f"#{ELEMENT_ID}").inner_text()
    found = re.search(r"camera frame (\d+)", text)
    return ("playing" if "playing" in text else "paused" if "paused" in text else text), int(found[1]) if found else -1


def wait_shown(page, predicate, timeout: float = 20.0) -> tuple[str, int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        now = shown(page)
        if predicate(now):
            return now
        time.sleep(0.1)
    raise AssertionError(f"the page shows {shown(page)}")


def test_play_pause_and_step_from_the_page(station, page):
    assert wait_shown(page, lambda s: s == ("paused", 1000)), "opens paused on the first frame"
    page.get_by_role("button", name=PLAY).click()
    state, frame = wait_shown(page, lambda s: s[0] == "playing" and s[1] > 1005)
    assert station.ui.tools.replay.state.playing
    page.get_by_role("button", name=PAUSE).click()
    _, stopped = wait_shown(page, lambda s: s[0] == "paused")
    time.sleep(1.0)
    assert shown(page) == ("paused", stopped), "paused means still"
    page.get_by_role("button", name=STEP_FORWARD).click()
    wait_shown(page, lambda s: s == ("paused", stopped + 1))
    page.get_by_role("button", name=STEP_FORWARD).click()
    wait_shown(page, lambda s: s == ("paused", stopped + 2))
    page.get_by_role("button", name=STEP_BACK).click()
    wait_shown(page, lambda s: s == ("paused", stopped + 1))
    assert station.ui.camera._frame == stopped + 1, "the camera monitor shows the frame stepped to"
    caption = page.get_by_text(re.compile(r"^frame \d+ · ")).first.inner_text()
    assert caption.startswith(f"frame {stopped + 1} ")
