"""Record a real Core's streams, replay them into the station's monitors: identical messages, seeking, stepping,
playing at a speed, loop; offline re-runs; the replay and log-info command lines."""

from __future__ import annotations

import logging
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from player.__main__ import build_core
from player.dock import Dock
from player.log_forwarder import text_log_handler
from player.outlets import Outlets
from player.recorder import LogRecorder
from player.vision.colour_table import ColourTable
from player.vision.colours import Colour
from protocol.log_reader import LogReader
from protocol.messages import PLAYER_STREAMS, CameraImage, CrashReport, Odometry, Pose2D
from protocol.schema import Message
from sim.body import SimBody
from sim.config import SimConfig
from station import __main__ as station_main
from station import cli
from station.replay import Replay
from station.ui import StationUI
from tests.rigs import Collector, viser_server

FRAMES = 60
CRASH_FRAME = 20
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A log of FRAMES camera frames of a real Core (every stream, a crash at CRASH_FRAME), and what was published."""
    directory = tmp_path_factory.mktemp("logs")
    body = SimBody(SimConfig(seed=3, camera=True))
    core = build_core(body)  # as the player daemon builds it: the truth monitor hooked
    dock = Dock(name="p", team=1, number=2, streams=PLAYER_STREAMS, commands=core.commands.names, port=0)
    recorder, collector = LogRecorder(directory), Collector()  # the collector: every message, beside the log
    core.dock = Outlets(dock, [recorder, collector])
    handler = text_log_handler(core.dock, lambda: core.frame.time if core.frame else 0.0)
    logging.getLogger("player").addHandler(handler)
    try:
        for k in range(FRAMES):
            if k == CRASH_FRAME:
                core.inject_fault("planner")
            core.step()
    finally:
        logging.getLogger("player").removeHandler(handler)
        path = recorder.stop()
        body.close()
    assert recorder.dropped == 0
    return path, collector.messages


@pytest.fixture(scope="module")
def ui():
    with viser_server() as server:
        ui = StationUI(server, "no player (replay)", command=None)
        yield ui
        ui.tools.stop()


def same(a: list, b: list) -> bool:
    return len(a) == len(b) and all(type(x) is type(y) and x == y for x, y in zip(a, b))


def test_record_then_replay_gives_identical_messages(recorded):
    path, published = recorded
    assert {m.TYPE for m in published} >= {"camera_image", "joint_states", "odometry", "ground_truth", "game_state",
                                           "crash_report", "text_log"}
    with LogReader(path) as reader:
        assert reader.complete and same([m.message for m in reader], published)
    delivered: list[Message] = []
    replay = Replay(delivered.append)
    try:
        replay.open(path)  # the first frame: everything up to it
        for _ in range(FRAMES - 1):
            replay.step(1)  # then every message of each frame
        assert same(delivered, published)
        images = [m.image for m in delivered if isinstance(m, CameraImage)]
        assert len(images) == FRAMES and images[5].dtype == np.uint8 and images[5].std() > 5  # raw, lossless
    finally:
        replay.stop()


def test_seeking_lands_on_the_right_frame_and_shows_that_moment(recorded, ui):
    path, published = recorded
    ui.tools.open(path)
    replay = ui.tools.replay
    assert replay.seek_frame_number(42)
    assert ui.camera._frame == 42 and replay.state.frame_number == 42
    truth_at_42 = [m for m in published if m.TYPE == "ground_truth"][42]
    ui.render()
    assert f"CRASH planner at frame {CRASH_FRAME}" in ui.log.text  # the crash is in the past at 42
    assert ui.field._truth == truth_at_42
    images = [m for m in published if isinstance(m, CameraImage)]
    replay.seek_time(images[10].time + 0.01)
    assert ui.camera._frame == 10
    replay.seek_frame_number(5)
    assert "CRASH" not in ui.log.text, "a seek back forgets what had not happened yet"
    replay.step(-1)
    assert ui.camera._frame == 4 and replay.state.frame_index == 4
    replay.step(1)
    assert ui.camera._frame == 5
    assert not replay.seek_frame_number(10_000) and ui.camera._frame == 5, "a frame not in the log: no move"
    replay.seek_frame_index(FRAMES + 50)
    assert replay.state.frame_index == FRAMES - 1  # clamped to the last frame


def test_playing_follows_log_time_at_the_chosen_speed_stops_at_the_end_and_loops(recorded):
    path, _ = recorded
    delivered: list[Message] = []
    replay = Replay(delivered.append)
    try:
        replay.open(path)
        replay.speed = 100.0
        assert replay.speed == 10.0
        replay.speed = 0.001
        assert replay.speed == 0.1
        replay.speed = 2.0
        start = replay.state.time
        began = time.monotonic()
        replay.play()
        time.sleep(0.4)
        advanced, elapsed = replay.state.time - start, time.monotonic() - began
        assert 0 < advanced <= 2.0 * elapsed + 0.1, "never faster than asked"
        replay.pause()
        paused_at = replay.state.time
        time.sleep(0.2)
        assert replay.state.time == paused_at, "paused means still"
        replay.speed = 10.0
        replay.play()
        deadline = time.monotonic() + 30
        while replay.state.playing and time.monotonic() < deadline:
            time.sleep(0.05)
        state = replay.state
        assert not state.playing and state.frame_index == FRAMES - 1, "stops at the end"
        crash_reports = [m for m in delivered if isinstance(m, CrashReport)]
        assert len(crash_reports) == 1, "events are never skipped while playing"
        replay.loop = True
        replay.play()
        seen_start, deadline = False, time.monotonic() + 30
        last = replay.state.time
        while time.monotonic() < deadline and not seen_start:
            time.sleep(0.02)
            now = replay.state.time
            seen_start, last = now < last, now
        assert seen_start and replay.state.playing, "loop: back to the start and on"
    finally:
        replay.stop()


def test_offline_colour_table_rerun_shows_beside_the_recorded_frame(recorded, ui, tmp_path):
    path, _ = recorded
    ui.tools.open(path)
    offline = ui.tools.offline_panel
    assert offline is not None
    offline.module_choice.value = "colour_table"  # runs its callback, as a user's choice does
    offline.enabled.value = True  # re-runs the frame shown
    ui.tools.replay.seek_frame_number(30)
    ui.render()
    assert "frame 30" in offline.caption and "green" in offline.caption
    uniform = tmp_path / "pink.ctab"
    ColourTable.uniform(Colour.PINK).save(uniform)
    assert offline.configure(f"table={uniform}")
    ui.render()
    assert "pink 100%" in offline.caption, "another colour table, the same recorded frame"
    assert not offline.configure("table=/nonexistent.ctab")
    ui.render()
    assert "nonexistent.ctab" in offline.caption and "not applied" in offline.caption
    assert not offline.configure("size=3")
    offline.enabled.value = False


def test_offline_vision_rerun_with_changed_parameters_feeds_a_second_set_of_monitors(recorded, ui):
    path, published = recorded
    ui.tools.open(path)
    offline = ui.tools.offline_panel
    offline.module_choice.value = "vision"
    offline.enabled.value = True
    ui.tools.replay.seek_frame_number(40)
    ui.render()
    caption = offline.caption
    assert "frame 40" in caption and "regions" in caption and " ms" in caption
    recorded_regions = next(m for m in published if m.TYPE == "regions" and m.frame == 40)
    assert f"{len(recorded_regions.area)} regions" in caption, "the same vision on the same frame: the same result"
    second = offline.monitors["classified_image"]
    assert second and type(second[0]) is type(ui.vision), "the live page's vision monitor, a second instance"
    assert offline.configure("regions.min_area=40000")
    ui.render()
    assert ", 0 regions" in offline.caption, "changed parameters, the same recorded frame"
    assert not offline.configure("regions.bogus=1")
    ui.render()
    assert "has no 'bogus'" in offline.caption
    assert not offline.configure("regions.min_area=0")
    ui.render()
    assert "min_area" in offline.caption and "not applied" in offline.caption
    offline.enabled.value = False
    offline.module_choice.value = "colour_table"


def test_cerberus_log_info_prints_channels_counts_duration_and_size(recorded, tmp_path, capsys):
    path, published = recorded
    assert cli.main(["log", "info", str(path)]) == 0
    text = capsys.readouterr().out
    counts = {t: sum(1 for m in published if m.TYPE == t) for t in {m.TYPE for m in published}}
    for name, count in counts.items():
        assert any(line.split()[:2] == [name, str(count)] for line in text.splitlines()), (name, text)
    with LogReader(path) as reader:
        duration = reader.duration
    assert f"{len(published)} messages" in text and "MB" in text and f"duration {duration:.2f} s" in text
    assert f"{FRAMES} camera frames (0..{FRAMES - 1})" in text and "complete" in text
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    assert cli.main(["log", "info", str(cut)]) == 0
    text = capsys.readouterr().out
    assert "not closed by its writer" in text and "warning: " in text and "partial record" in text
    junk = tmp_path / "junk.mcap"
    junk.write_text("not a log")
    assert cli.main(["log", "info", str(junk)]) == 2
    err = capsys.readouterr().err
    assert "not an MCAP log" in err and str(junk) in err


def test_cerberus_station_replay_opens_straight_into_the_log(recorded, tmp_path, capsys):
    path, _ = recorded
    proc = subprocess.Popen([sys.executable, "-m", "station", "--replay", str(path), "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        line = ""
        while not line.startswith("station:"):  # after viser's banner
            line = proc.stdout.readline()
            assert line, "the station exited"
        assert line.startswith("station: http://127.0.0.1:") and f"replay {path}" in line
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert station_main.main(["--replay", str(tmp_path / "none.mcap"), "--port", "0"]) == 2
    assert "cannot open log" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        station_main.main([])
    assert exit_info.value.code == 2 and "--replay FILE" in capsys.readouterr().err


def test_replaying_a_log_whose_odometry_only_was_recorded(tmp_path):
    rec = LogRecorder(tmp_path)
    for k in range(10):
        rec.record(Odometry(k / 30, Pose2D(k, 0, 0)))
    path = rec.stop()
    delivered: list[Message] = []
    replay = Replay(delivered.append)
    try:
        replay.open(path)  # no camera: every message is a frame of the timeline
        replay.step(3)
        assert replay.state.frame_count == 10 and delivered[-1].pose.x == 3
    finally:
        replay.stop()
