"""The station against a real player process over loopback TCP: frames, commands, a killed station,
a restarted player, a wrong token, the monitor page's panels, and the two command-line tools."""

from __future__ import annotations

import math
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import tracemalloc
import urllib.request
from collections.abc import Callable

import msgpack
import numpy as np
import pytest

from protocol.errors import ProtocolError
from protocol.framing import HEADER, Connection, frame
from protocol.messages import PLAYER_STREAMS, CameraImage, Error, JointStates, PlayerStatus, Subscribe, Welcome
from protocol.robot import CAMERA_HEIGHT, CAMERA_WIDTH, JOINT_INDEX
from protocol.schema import PROTOCOL_VERSION, Message
from station.address import parse_address
from station.app import StationApp
from station.link import CONNECTED, DISCONNECTED, CommandTimeout, LinkError, LinkState, PlayerLink
from station.player_process import PlayerProcess, free_port
from station.ui import EVERY_MESSAGE
from tests.hostile import MB, send_junk
from tests.rigs import private_gc
from tests.waiting import wait_for

pytestmark = pytest.mark.timeout(120)


class Frames:
    """A camera_image handler keeping (wall time, frame number) of each image."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.seen: list[tuple[float, int]] = []
        self.last: CameraImage | None = None

    def __call__(self, msg: CameraImage) -> None:  # type: ignore[override]
        with self.lock:
            self.seen.append((time.monotonic(), msg.frame))
            self.last = msg

    def count(self) -> int:
        with self.lock:
            return len(self.seen)

    def rate(self, seconds: float) -> float:
        """Player frames per wall second over the next `seconds`, from the frame numbers received."""
        with self.lock:
            start = len(self.seen)
        time.sleep(seconds)
        with self.lock:
            window = self.seen[start:]
        assert len(window) >= 2, "no camera images during the window"
        (t0, f0), (t1, f1) = window[0], window[-1]
        return (f1 - f0) / (t1 - t0)


def start_player(port: int = 0, seed: int = 1, token: str | None = None) -> PlayerProcess:
    """A real player process; its GameController port is private so that no stray packet changes its game."""
    return PlayerProcess(port, seed=seed, token=token, extra=private_gc(), quiet=True).start()


@pytest.fixture(scope="module")
def player():
    process = start_player()
    process.wait_listening(60.0)
    yield process
    process.stop()


def open_link(port: int, streams: dict[str, float], **kwargs) -> PlayerLink:
    """A link to the local player on `port` (start it with `with`)."""
    return PlayerLink("127.0.0.1", port, streams=streams, **kwargs)


# --- frames and commands -------------------------------------------------------------


def test_frames_arrive_at_the_link(player):
    frames = Frames()
    with open_link(player.port, {CameraImage.TYPE: 60.0}) as link:
        link.add_handler(CameraImage.TYPE, frames)
        assert link.wait_connected(10.0), str(link.state)
        welcome = link.welcome
        assert isinstance(welcome, Welcome)
        assert (welcome.team, welcome.number) == (1, 2)
        assert set(PLAYER_STREAMS) <= set(welcome.streams)
        assert {"ping", "status", "set_head", "head_scan"} <= set(welcome.commands)
        wait_for(lambda: frames.count() >= 15, 10.0, "15 camera images")
    image = frames.last
    assert image is not None and image.image.shape == (CAMERA_HEIGHT, CAMERA_WIDTH, 3)
    assert image.image.dtype == np.uint8 and image.image.std() > 1.0  # a rendered picture, not a blank
    numbers = [f for _, f in frames.seen]
    assert numbers == sorted(set(numbers)), "frame numbers go up, without repeats"
    assert str(link.state) == "disconnected: stopped"


def test_subscriptions_change_while_connected(player):
    frames = Frames()
    with open_link(player.port, {}) as link:
        link.add_handler(CameraImage.TYPE, frames)
        assert link.wait_connected(10.0)
        time.sleep(0.3)
        assert frames.count() == 0, "nothing arrives unasked"
        link.subscribe({CameraImage.TYPE: 60.0})
        wait_for(lambda: frames.count() >= 5, 5.0, "images after subscribing")
        link.subscribe({CameraImage.TYPE: 0.0})
        time.sleep(0.3)  # what was already on its way
        stopped_at = frames.count()
        time.sleep(0.5)
        assert frames.count() == stopped_at, "no images after unsubscribing"


def test_commands_round_trip_and_refusals_come_back_as_results(player):
    with open_link(player.port, {}) as link:
        assert link.wait_connected(10.0)
        pong = link.command("ping")
        assert pong.ok and pong.text == "pong"
        status = link.command("status")
        assert status.ok and status.value["frame"] >= 0
        unknown = link.command("no_such_command")
        assert not unknown.ok and "unknown command" in unknown.text
        bad = link.command("set_head", {"pan": "left"})
        assert not bad.ok and "pan" in bad.text


def test_command_without_connection_or_answer_raises_clearly(player):
    closed = open_link(free_port(), {})
    with pytest.raises(LinkError, match="not sent: link is"):
        closed.command("ping")
    with open_link(player.port, {}) as link:
        assert link.wait_connected(10.0)
        player.pause()  # the player hangs: connection open, nobody answers
        try:
            started = time.monotonic()
            with pytest.raises(CommandTimeout, match=r"'ping' \(id \d+\) got no answer within 0.5 s"):
                link.command("ping", timeout=0.5)
            assert time.monotonic() - started < 2.0
        finally:
            player.resume()
        assert link.command("ping", timeout=5.0).ok, "the link survives a timed-out command"
        assert link.state.connected


def test_a_failing_handler_does_not_end_the_link(player):
    frames = Frames()

    def broken(_msg: CameraImage) -> None:
        raise RuntimeError("a bug in a panel")

    with open_link(player.port, {CameraImage.TYPE: 60.0}) as link:
        link.add_handler(CameraImage.TYPE, broken)
        link.add_handler(CameraImage.TYPE, frames)
        wait_for(lambda: frames.count() >= 10, 10.0, "images despite a raising handler")
        assert link.handler_errors >= 10 and link.state.connected


# --- a killed station, a restarted player, a wrong token ----------------------------------


def test_a_stalled_then_killed_station_does_not_change_the_player_frame_rate(player):
    frames = Frames()
    statuses: list[PlayerStatus] = []
    with open_link(player.port, {CameraImage.TYPE: 60.0, PlayerStatus.TYPE: 10.0}) as observer:
        observer.add_handler(CameraImage.TYPE, frames)
        observer.add_handler(PlayerStatus.TYPE, statuses.append)
        wait_for(lambda: frames.count() >= 5, 10.0, "observer images")
        before = frames.rate(2.5)

        # A station that asks for everything and never reads: its socket buffers fill up.
        victim_sock = socket.create_connection(("127.0.0.1", player.port))
        victim_sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        victim = Connection(victim_sock)
        victim.client_handshake("station", "victim")
        victim.send(Subscribe({s: EVERY_MESSAGE for s in PLAYER_STREAMS}))
        wait_for(lambda: statuses and statuses[-1].stations == 2, 5.0, "player counts the victim")
        stalled = frames.rate(2.5)

        # Killed: unread data plus SO_LINGER 0 makes the kernel reset the connection, as a crash would.
        victim_sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        victim_sock.close()
        after = frames.rate(2.5)
        wait_for(lambda: statuses[-1].stations == 1, 5.0, "player notices the killed station")
        assert observer.state.connected
    print(f"player frame rate: before {before:.1f}, stalled station {stalled:.1f}, after the kill {after:.1f} fps")
    assert before > 15.0, "the player runs at roughly real time"
    # Generous: this machine also runs the test process; a slowed player would show a large drop.
    assert stalled > 0.7 * before
    assert after > 0.7 * before


def test_a_restarted_player_is_reconnected_by_itself():
    first = start_player(seed=2)
    port = first.wait_listening(60.0)
    frames = Frames()
    states: list[LinkState] = []
    with open_link(port, {CameraImage.TYPE: 60.0}) as link:
        link.add_handler(CameraImage.TYPE, frames)
        link.on_state(states.append)
        wait_for(lambda: frames.count() >= 5, 15.0, "images from the first player")
        first_welcome = link.welcome
        first.kill()
        wait_for(lambda: link.state.phase == DISCONNECTED, 5.0, "link notices the killed player")
        assert "connection lost" in link.state.reason
        time.sleep(1.0)  # a few refused attempts meanwhile, with backoff
        assert "cannot connect" in link.state.reason and link.welcome is None
        second = start_player(port, seed=2)
        try:
            second.wait_listening(60.0)
            listening = time.monotonic()
            wait_for(lambda: link.state.connected, 5.0, "link reconnects to the new player")
            # The backoff tops out near 2 s: the link comes back within one step of it.
            assert time.monotonic() - listening < 2.5
            assert link.welcome is not None and link.welcome is not first_welcome
            count = frames.count()
            wait_for(lambda: frames.count() >= count + 5, 15.0, "images from the second player")
        finally:
            second.stop()
    phases = [s.phase for s in states]
    assert phases[:2] == ["connecting", CONNECTED]
    assert phases.count(CONNECTED) == 2 and phases[-1] == DISCONNECTED


def test_wrong_token_is_refused_with_a_clear_state():
    guarded = start_player(seed=3, token="s3cret")
    try:
        port = guarded.wait_listening(60.0)
        for token in ("wrong", None):
            with open_link(port, {CameraImage.TYPE: 60.0}, token=token) as link:
                wait_for(lambda: "refused" in str(link.state), 5.0, "refusal")
                refused = link.state
                time.sleep(0.6)  # retries keep the same, steady state
                state = link.state
                assert state.since == refused.since, "no flicker while retrying"
                assert str(state) == "disconnected: protocol error: handshake refused: token: wrong or missing token"
                assert link.running, "the link keeps trying, it does not die"
        with open_link(port, {}, token="s3cret") as link:
            assert link.wait_connected(10.0), str(link.state)
    finally:
        guarded.stop()


class HostilePlayer:
    """Not a player: a peer on real TCP that shakes hands as one, then runs `act(conn)` in each session
    and keeps every message the station sends it."""

    def __init__(self, act: Callable[[Connection], None]) -> None:
        self.act = act
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.sessions: list[Connection] = []
        self.received: list[Message] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                sock, _ = self.server.accept()
            except OSError:
                return
            conn = Connection(sock)
            self.sessions.append(conn)
            try:
                conn.server_handshake()
                conn.send(Welcome(PROTOCOL_VERSION, "liar", 9, 9, (CameraImage.TYPE, PlayerStatus.TYPE), ("ping",)))
                time.sleep(0.1)  # the link is connected by now: what follows comes mid-session
                self.act(conn)
                while True:
                    self.received.append(conn.receive(5.0).message)
            except (OSError, ProtocolError):
                pass

    def errors(self) -> list[Error]:
        """The Errors the station sent."""
        return [m for m in list(self.received) if isinstance(m, Error)]

    def close(self) -> None:
        self.server.close()
        for conn in self.sessions:
            conn.close()


def test_a_player_announcing_an_overlong_frame_is_cut_off_saying_why_and_reconnected():
    def overlong_then_junk(conn: Connection) -> None:
        conn.send_raw(HEADER.pack(1 << 30))
        send_junk(conn.send_raw, 64)

    player = HostilePlayer(overlong_then_junk)
    states: list[LinkState] = []
    link = open_link(player.port, {CameraImage.TYPE: 60.0})
    link.on_state(states.append)
    tracemalloc.start()
    link.start()
    try:
        # A session counts once the link has seen it connected (accept comes before the handshake).
        wait_for(
            lambda: [s.phase for s in list(states)].count(CONNECTED) >= 3,
            20.0,
            "the link reconnects after each framing fault",
        )
        _, peak = tracemalloc.get_traced_memory()
        assert link.running
        wait_for(lambda: len(player.errors()) >= 2, what="the player is told why, each time")
    finally:
        tracemalloc.stop()
        link.stop()
        player.close()
    assert peak < 8 * MB, f"the station held {peak / MB:.0f} MB of a player's junk"
    errors = [s for s in states if s.phase == DISCONNECTED and s.reason.startswith("protocol error:")]
    assert errors and f"peer announced a frame of {1 << 30} bytes" in errors[0].reason
    error = player.errors()[0]
    assert error.code == "framing" and f"{1 << 30} bytes" in error.text and "closing the link" in error.text


def test_a_malformed_message_from_the_player_is_answered_and_skipped():
    status = PlayerStatus(1.0, 30, 30.0, 1.0, 2.0, 0, 0, 1)

    def garbage_then_status(conn: Connection) -> None:
        conn.send_raw(frame(b"\xc1 is no msgpack"))
        conn.send(status)

    player = HostilePlayer(garbage_then_status)
    statuses: list[Message] = []
    link = open_link(player.port, {PlayerStatus.TYPE: 1.0})
    link.add_handler(PlayerStatus.TYPE, statuses.append)
    try:
        link.start()
        wait_for(lambda: statuses, 10.0, "the message after the malformed one arrives")
        assert statuses == [status] and link.state.connected, str(link.state)
        wait_for(lambda: player.errors(), what="the station answers the malformed message")
        (error,) = player.errors()
        assert error.code == "malformed" and "not a msgpack message" in error.text
        assert link.malformed == 1
    finally:
        link.stop()
        player.close()


def test_a_megabyte_type_name_from_the_player_is_answered_in_a_short_error():
    def huge_type_name(conn: Connection) -> None:
        conn.send_raw(frame(msgpack.packb({"type": "x" * MB, "seq": 1, "t": 0.0, "body": {}})))

    player = HostilePlayer(huge_type_name)
    link = open_link(player.port, {})
    try:
        link.start()
        wait_for(lambda: player.errors(), 10.0, "the station answers the unknown type")
        error = player.errors()[0]
        assert error.code == "malformed" and error.text.startswith("unknown message type 'xxx")
        assert len(error.text) < 200, f"the station echoed {len(error.text)} characters of the player's name"
        assert link.state.connected, str(link.state)
    finally:
        link.stop()
        player.close()


# --- the monitor page, at handle level --------------------------------------------------------


def test_station_app_shows_the_player_and_drives_its_head(player):
    joints: list[JointStates] = []
    with StationApp("127.0.0.1", player.port, port=0) as app, open_link(player.port, {JointStates.TYPE: 60.0}) as probe:
        probe.add_handler(JointStates.TYPE, joints.append)
        assert app.url.startswith("http://127.0.0.1:")
        wait_for(lambda: app.ui.camera.shown >= 10, 15.0, "camera images shown")
        assert "connected" in app.ui.connection.content and "player 1-2" in app.ui.connection.content
        wait_for(lambda: "frame" in app.ui.status.content, 5.0, "player status panel")
        wait_for(lambda: "head_pan" in app.ui.joints.content, 5.0, "joints table")
        wait_for(lambda: app.ui.field.robot.visible, 5.0, "robot placed on the field")

        app.ui.head.sliders["head_pan"].value = 30.0  # as a user would: on_update sends set_head
        assert app.ui.head.feedback.count("set_head: ok") == 1
        pan = JOINT_INDEX["head_pan"]
        wait_for(
            lambda: joints and abs(float(joints[-1].targets[pan]) - math.radians(30.0)) < math.radians(2.0),
            5.0,
            "head pan target at 30 deg",
        )
        app.ui.head.scan.value = True
        assert "head_scan: ok: scanning" in app.ui.head.feedback
        app.ui.head.sliders["head_nod"].value = 10.0  # pointing the head ends the scan, and the page says so
        assert app.ui.head.scan.value is False and "set_head: ok" in app.ui.head.feedback
    assert "stopped" in app.ui.connection.content


# --- command line ------------------------------------------------------------------------------


def test_parse_address_accepts_host_port_and_names_the_fault():
    assert parse_address("127.0.0.1:54000") == ("127.0.0.1", 54000)
    assert parse_address("[::1]:9") == ("::1", 9)
    for text, fault in [("54000", "HOST:PORT"), ("host:", "HOST:PORT"), ("h:x", "not a number"),
                        ("h:70000", "outside"), ("::1:5", "brackets")]:
        with pytest.raises(ValueError, match=fault):
            parse_address(text)


def run_tool(args: list[str]) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )


def read_match(process: subprocess.Popen[str], pattern: str, timeout: float) -> re.Match[str]:
    """The first match of `pattern` in the tool's stdout (which is drained from then on)."""
    found: list[re.Match[str]] = []

    def scan() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            match = re.search(pattern, line)
            if match and not found:
                found.append(match)

    threading.Thread(target=scan, daemon=True).start()
    wait_for(lambda: found or process.poll() is not None, timeout, f"the tool prints {pattern!r}")
    assert found, f"exited with {process.returncode}: {process.stderr.read() if process.stderr else ''}"
    return found[0]


def test_cerberus_station_rejects_a_malformed_player_address():
    result = subprocess.run([sys.executable, "-m", "station", "--player", "nohost"], capture_output=True, text=True)
    assert result.returncode == 2
    assert "--player: 'nohost' is not HOST:PORT" in result.stderr


def test_cerberus_station_serves_the_page_and_stops_on_sigterm(player):
    tool = run_tool(["-m", "station", "--player", f"127.0.0.1:{player.port}", "--port", "0"])
    try:
        url = read_match(tool, r"(http://127\.0\.0\.1:\d+)", 30.0).group(1)
        with urllib.request.urlopen(url, timeout=5.0) as page:
            assert page.status == 200 and b"<html" in page.read().lower()
        tool.send_signal(signal.SIGTERM)
        assert tool.wait(10.0) == 0
    finally:
        tool.kill()


DEMO_LINE = r"station at (http://127\.0\.0\.1:\d+).*player pid (\d+) on 127\.0\.0\.1:(\d+)"


def test_cerberus_demo_runs_a_player_and_a_station_and_stops_both_on_ctrl_c():
    tool = run_tool(["-m", "station.cli", "demo", "--station-port", "0", "--seed", "4"])
    try:
        found = read_match(tool, DEMO_LINE, 60.0)
        url, player_port = found.group(1), int(found.group(3))
        with urllib.request.urlopen(url, timeout=5.0) as page:
            assert page.status == 200
        statuses: list[PlayerStatus] = []
        with open_link(player_port, {PlayerStatus.TYPE: 10.0}) as probe:
            probe.add_handler(PlayerStatus.TYPE, statuses.append)
            wait_for(lambda: statuses and statuses[-1].stations == 2, 60.0, "the demo's station and ours connected")
        tool.send_signal(signal.SIGINT)
        assert tool.wait(15.0) == 0
        with pytest.raises(OSError):
            socket.create_connection(("127.0.0.1", player_port), timeout=1.0).close()  # the player is gone too
    finally:
        tool.kill()


def test_cerberus_demo_says_so_and_exits_non_zero_when_its_player_dies():
    tool = run_tool(["-m", "station.cli", "demo", "--station-port", "0"])
    try:
        player_pid = int(read_match(tool, DEMO_LINE, 60.0).group(2))
        os.kill(player_pid, signal.SIGKILL)
        assert tool.wait(15.0) == 1
        assert "the player exited with code -9; stopping" in (tool.stderr.read() if tool.stderr else "")
    finally:
        tool.kill()
