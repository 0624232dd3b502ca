"""A real player process recording (--record), a station on it: the station's recording, an injected fault on
its way to the crash list and into the replay, and the station's console panel talking to the player's console."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from player.__main__ import parse_args
from protocol.codec import Envelope
from protocol.log_reader import LogReader
from protocol.messages import CameraImage
from station.app import StationApp
from station.crashlog import crash_log_beside
from station.player_process import PlayerProcess
from station.recording import SESSION_TYPES
from station.ui import DEFAULT_STREAMS, EVERY_MESSAGE
from tests.rigs import private_gc
from tests.waiting import wait_for

pytestmark = pytest.mark.timeout(180)


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    player_dir = tmp_path_factory.mktemp("player-logs")
    station_dir = tmp_path_factory.mktemp("station-logs")
    player = PlayerProcess(0, seed=4, extra=[*private_gc(), "--record", str(player_dir)], quiet=True).start()
    try:
        port = player.wait_listening(60.0)
        app = StationApp("127.0.0.1", port, port=0, log_directory=station_dir).start()
        try:
            assert app.link.wait_connected(30.0)
            wait_for(lambda: app.ui.camera.shown > 5, 30.0, what="camera images")
            yield player, app, player_dir, station_dir
        finally:
            app.stop()
    finally:
        player.stop()


def test_the_station_records_what_it_receives(rig):
    _, app, _, station_dir = rig
    received: list = []

    def collect(envelope: Envelope, _: float) -> None:
        if envelope.message.TYPE not in SESSION_TYPES:
            received.append(envelope.message)

    app.link.add_envelope_handler(collect)  # after the recorder's handler: sees the same messages, in order
    replay = app.ui.tools.replay_panel
    replay.toggle_recording()
    assert app.ui.tools.recorder.recording
    time.sleep(2.0)
    replay.toggle_recording()
    path = app.ui.tools.recorder.last.path
    assert path.parent == station_dir and not app.ui.tools.recorder.recording
    with LogReader(path) as reader:
        recorded = [m.message for m in reader]
        assert reader.complete and {"camera_image", "joint_states", "ground_truth"} <= set(reader.types)
    assert len(recorded) > 30
    start = next(i for i, m in enumerate(received) if type(m) is type(recorded[0]) and m == recorded[0])
    assert received[start : start + len(recorded)] == recorded, "a contiguous run of what the link received"
    app.ui.render()
    assert path.name in app.ui.tools.replay_panel._record_note.content


def test_an_injected_fault_travels_to_the_crash_list_and_into_the_stations_recording(rig):
    _, app, _, _ = rig
    app.link.subscribe({"camera_image": EVERY_MESSAGE})  # every frame (at 30 Hz the dock may skip a late one)
    time.sleep(0.5)
    app.ui.tools.replay_panel.toggle_recording()  # the station records while the crash happens
    result = app.link.command("fault", {"module": "planner"})
    assert result.ok
    crashes = app.ui.tools.crashes
    wait_for(lambda: len(crashes) >= 1, 30.0, what="the crash report")
    crash = crashes.items[-1]
    entry = crash.entry
    assert entry.module == "planner" and "ModuleFault" in entry.exception and entry.frame > 0
    file, line, function, source = entry.location
    assert file.endswith("player/core.py") and function == "_run" and source.startswith("raise ModuleFault")
    panel = app.ui.tools.crashes_panel
    assert panel.fetch_from_player() == 0, "the player's crash log holds the same crash: listed once"
    assert len(crashes) == 1
    app.ui.render()
    assert "planner" in panel._table.content and "core.py:" in panel._table.content
    assert panel.choice.value.startswith(f"frame {entry.frame}")
    time.sleep(1.5)  # a few frames after the crash
    app.ui.tools.replay_panel.toggle_recording()
    assert panel.show_in_replay(panel.choice.value), panel._message
    assert app.ui.camera._frame == entry.frame and app.ui.tools.replay.reader.path == app.ui.tools.recorder.last.path
    app.ui.tools.replay_panel.back_to_live()
    app.link.subscribe({"camera_image": DEFAULT_STREAMS["camera_image"]})


def test_the_console_panel_talks_to_the_players_console(rig):
    _, app, _, _ = rig
    console = app.ui.tools.console_panel
    assert console.send("status")
    wait_for(lambda: "ok: frame" in console.text, 30.0, what="the status answer")
    assert console.send("get walk pStep")
    wait_for(lambda: "ok: pStep = " in console.text, 30.0, what="the parameter")
    assert console.send("nonsense")
    wait_for(lambda: "unknown command 'nonsense'" in console.text, 30.0, what="the refusal")
    app.ui.render()
    assert "ok: frame" in console._output.content


def test_the_players_own_log_replays_and_the_crash_list_jumps_to_the_crash(rig):
    player, app, player_dir, _ = rig
    crash = app.ui.tools.crashes.items[-1]
    assert player.stop() == 0
    (path,) = player_dir.glob("*.mcap")
    beside = crash_log_beside(path)
    assert beside.exists() and "fault injected into planner" in beside.read_text()
    with LogReader(path) as reader:
        assert reader.complete and {"camera_image", "crash_report", "text_log", "player_status"} <= set(reader.types)
    app.ui.tools.open(path)
    panel = app.ui.tools.crashes_panel
    app.ui.render()
    label = next(label for label, c in panel._labels.items() if c.key == crash.key)
    assert panel.show_in_replay(label)
    assert app.ui.camera._frame == crash.entry.frame == app.ui.tools.replay.state.frame_number
    shown = app.ui.camera._frame
    time.sleep(0.3)
    assert app.ui.camera._frame == shown, "the live feed is held back while a log is open"
    app.ui.tools.replay_panel.back_to_live()
    assert not app.ui.tools.showing_replay


def test_bad_recording_options_are_refused_by_name(capsys, tmp_path):
    for argv, text in (
        (["--sim", "--record", str(tmp_path), "--record-streams", "camera_image,bogus"], "unknown stream(s) bogus"),
        (["--sim", "--record-streams", "odometry"], "--record-streams needs --record DIR"),
        (["--sim", "--console-port", "70000"], "outside -1..65535"),
    ):
        with pytest.raises(SystemExit):
            parse_args(argv)
        assert text in capsys.readouterr().err
    args = parse_args(["--sim", "--record", str(tmp_path), "--record-streams", "odometry, text_log"])
    assert args.record_streams == ["odometry", "text_log"] and Path(args.record) == tmp_path
    assert CameraImage.TYPE not in args.record_streams
