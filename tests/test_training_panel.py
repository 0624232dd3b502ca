"""The walk-training panel (Fig. 6.13): at the handle level, and in a real browser on the station page."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from station.panels.training import TrainingPanel
from station.ui import StationUI
from tests.plot_pixels import MIN_LINE_PIXELS, series_pixels
from tests.rigs import browser_page, needs_chromium, viser_server
from tests.waiting import fill_and_wait, wait_for

WALK_INIT = Path(__file__).resolve().parent.parent / "station" / "training" / "walk_init.txt"


def tiny_init(folder: Path) -> Path:
    """The shipped walk init file cut down to 2 generations of 2 individuals."""
    text = WALK_INIT.read_text()
    for old, new in (("mu:            4", "mu: 1"), ("lambda:        16", "lambda: 2"), ("rho:           2", "rho: 1"),
                     ("generations:   15", "generations: 2")):
        text = text.replace(old, new)
    path = folder / "tiny.init"
    path.write_text(text)
    return path


@pytest.fixture
def server():  # type: ignore[no-untyped-def]
    """A server for each test: each builds its own panel (or station page) on it."""
    with viser_server() as s:
        yield s


def test_panel_trains_shows_progress_and_resumes(server, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    panel = TrainingPanel(server, command=None, folder=str(tmp_path / "out"))
    panel.init_path.value = str(tiny_init(tmp_path))
    panel.backend.value = "serial"
    panel.motion_time.value = 0.5
    panel.tries.value = 1
    assert panel.start_training()
    assert panel.start.disabled and not panel.stop.disabled
    assert not panel.start_training()  # one training at a time
    assert panel.wait(120.0)
    panel.render()
    assert panel.status_text.startswith("done")
    assert panel.generation.value == "2 / 2"
    assert panel.best.value != "-" and float(panel.best.value) > 0.0  # the walk goes forward
    assert panel.progress.value == 100.0
    generations, best, mean, overall = panel.plot.data
    assert list(generations) == [0.0, 1.0] and overall[-1] >= overall[0]
    assert not panel.start.disabled and panel.stop.disabled
    assert (tmp_path / "out" / "output.txt").exists() and (tmp_path / "out" / "walk.toml").exists()
    # Start again on the finished folder: it resumes from the checkpoint and has nothing left to do.
    assert panel.start_training() and panel.wait(30.0)
    assert panel.status_text.startswith("done")


def test_panel_says_what_is_wrong_with_an_init_file_and_needs_a_player_for_robot_trials(server, tmp_path) -> None:  # type: ignore[no-untyped-def]
    panel = TrainingPanel(server, command=None, folder=str(tmp_path / "out"))
    bad = tmp_path / "bad.init"
    bad.write_text(WALK_INIT.read_text().replace("rho:           2", "rho:           9"))
    panel.init_path.value = str(bad)
    assert not panel.start_training()
    assert f"{bad}:9: rho:" in panel.status_text and "cannot exceed mu" in panel.status_text
    panel.init_path.value = str(WALK_INIT)
    panel.backend.value = "robot"
    assert not panel.start_training() and "no player" in panel.status_text
    assert not panel.running


@pytest.mark.timeout(180)
@needs_chromium
def test_training_tab_in_the_browser(server, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    ui = StationUI(server, "no player", command=None)
    ui.training.folder.value = str(tmp_path / "out")
    with browser_page(f"http://127.0.0.1:{server.get_port()}") as page:
        page.get_by_text("Training", exact=True).click(timeout=20_000)
        init = page.locator(
            "xpath=//label[text()='Init file']/following::input[1]"
        )  # a text input's label has no target
        init.fill(str(tiny_init(tmp_path)))
        init.press("Enter")
        wait_for(lambda: ui.training.init_path.value.endswith("tiny.init"), 10.0, "the init file's path")
        fill_and_wait(
            page.get_by_label("MOTIONTIME (s)"), "0.5", lambda: ui.training.motion_time.value == 0.5, "MOTIONTIME"
        )
        fill_and_wait(page.get_by_label("NUMOFTRY"), "1", lambda: ui.training.tries.value == 1, "NUMOFTRY")
        ui.training.backend.value = "serial"  # the dropdown's menu is a portal; the value reaches the server alike
        page.get_by_role("button", name="Start training").click()
        wait_for(
            lambda: ui.training.running or ui.training.status_text.startswith("done"), 20.0, "the training to start"
        )
        assert ui.training.wait(120.0)
        for _ in range(3):
            ui.render()
            time.sleep(0.2)
        page.get_by_text("status: done").wait_for(timeout=20_000)
        page.screenshot(path=str(tmp_path / "training.png"))  # to look at by hand
        assert page.locator("xpath=//label[text()='Generation']/following::input[1]").input_value() == "2 / 2"
        # The plot was on the page before its first data: it draws the curves all the same.
        for series, colour in (("mean", "#2ca02c"), ("overall best", "#d62728")):  # best: under overall best
            wait_for(
                lambda c=colour: series_pixels(page, "fitness over generations", c) >= MIN_LINE_PIXELS,
                10.0,
                f"the {series} fitness curve on the plot's canvas",
            )
