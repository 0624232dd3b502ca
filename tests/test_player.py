"""The player end to end: Core + SimBody + Dock in process, and the daemon as a process with UDP."""

from __future__ import annotations

import random
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from running_core import RunningCore, collect

from protocol import gamecontroller as gc
from protocol import robot
from protocol.framing import Connection
from protocol.messages import (
    CameraImage,
    Command,
    CommandResult,
    CrashReport,
    GameState,
    GroundTruth,
    JointStates,
    Subscribe,
)
from tests.rigs import refereed_player

PAN = robot.JOINT_INDEX["head_pan"]


def test_core_streams_camera_and_the_robot_stands_and_scans():
    with RunningCore() as rc:
        conn = rc.station({"camera_image": 100.0, "joint_states": 100.0, "ground_truth": 100.0})
        got = collect(conn, 4.0)
        deadline = time.monotonic() + 30.0  # a loaded machine runs the player slower than real time
        while max((m.time for m in got if isinstance(m, GroundTruth)), default=0.0) <= 3.0:
            assert time.monotonic() < deadline, "the player ran less than 3 s of simulated time in 34 s"
            got += collect(conn, 1.0)
        conn.close()
        images = [m for m in got if isinstance(m, CameraImage)]
        joints = [m for m in got if isinstance(m, JointStates)]
        truth = [m for m in got if isinstance(m, GroundTruth)]
        assert len(images) >= 10 and images[-1].image.shape == (robot.CAMERA_HEIGHT, robot.CAMERA_WIDTH, 3)
        assert images[-1].frame > images[0].frame
        assert truth[-1].time > 3.0  # several simulated seconds ran
        pans = np.array([m.positions[PAN] for m in joints if m.time > 1.0])
        assert pans.max() - pans.min() > 0.5  # the head really sweeps (measured, not commanded)
        assert min(t.robot_height for t in truth) > 0.08  # still standing
        assert max(abs(t.robot_roll) for t in truth) < 0.2


def test_module_fault_is_reported_and_the_core_carries_on():
    with RunningCore(camera=False) as rc:
        conn = rc.station({"crash_report": 100.0})
        conn.send(Command(1, "fault", {"module": "motion"}))
        conn.send(Command(2, "fault", {"module": "nonexistent"}))
        conn.send(Command(3, "no_such_command"))
        got = collect(conn, 2.0)
        results = {m.id: m for m in got if isinstance(m, CommandResult)}
        crashes = [m for m in got if isinstance(m, CrashReport)]
        assert results[1].ok and not results[2].ok and "nonexistent" in results[2].text
        assert not results[3].ok and "unknown command" in results[3].text
        assert len(crashes) == 1 and crashes[0].module == "motion" and "ModuleFault" in crashes[0].exception
        assert "Traceback" in crashes[0].traceback
        frame_at_crash = crashes[0].frame
        time.sleep(0.5)
        assert rc.core.frame.frame > frame_at_crash + 5  # the loop went on
        assert rc.core.crashes == 1
        conn.close()


def control_packet(team: int, state: int, penalty: int = 0, number: int = 2) -> bytes:
    players = [gc.RobotInfo() for _ in range(gc.MAX_PLAYERS)]
    players[number - 1] = gc.RobotInfo(penalty, 30 if penalty else 0)
    ours = gc.TeamInfo(team_number=team, players=tuple(players))
    return gc.pack_control(gc.ControlPacket(state=state, teams=(ours, gc.TeamInfo(team_number=99))))


@pytest.fixture
def daemon():
    with refereed_player() as player:
        yield player


def latest_state(conn: Connection, seconds: float = 1.5) -> GameState:
    states = [m for m in collect(conn, seconds) if isinstance(m, GameState)]
    assert states, "no game_state message arrived"
    return states[-1]


def test_gamecontroller_drives_the_daemon_and_bad_datagrams_do_not(daemon):
    proc, port, gc_port, returns = daemon
    conn = Connection.connect("127.0.0.1", port)
    conn.client_handshake("station")
    conn.send(Subscribe({"game_state": 20.0}))
    first = conn.receive(timeout=60).message  # the first frame may wait for numba to load its kernels
    assert isinstance(first, GameState) and first.state == "INITIAL"

    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    udp.sendto(control_packet(5, 3, number=3), ("127.0.0.1", gc_port))  # PLAYING
    game = latest_state(conn)
    assert game.state == "PLAYING" and game.packets_received >= 1
    data, _ = returns.recvfrom(1024)
    ret = gc.unpack_return(data)
    assert (ret.player_number, ret.team_number, ret.fallen) == (3, 5, False)

    rng = random.Random(7)
    valid = control_packet(5, 1, number=3)
    for i in range(1000):
        if i % 2:
            junk = bytes(rng.randrange(256) for _ in range(rng.randrange(200)))
        else:
            junk = bytearray(valid)
            junk[rng.randrange(5)] ^= 1 + rng.randrange(255)  # corrupt header or version
            junk = bytes(junk)
        udp.sendto(junk, ("127.0.0.1", gc_port))
    # A flood can overflow the socket buffer, so, like the GameController (about 2 Hz), keep sending.
    penalised = control_packet(5, 3, penalty=2, number=3)
    deadline = time.monotonic() + 20
    while True:
        udp.sendto(penalised, ("127.0.0.1", gc_port))
        game = latest_state(conn, 0.5)
        if game.penalty == "PUSHING" or time.monotonic() > deadline:
            break
    assert proc.returncode is None
    assert game.state == "PLAYING" and game.penalty == "PUSHING" and game.packets_rejected >= 500, game
    udp.close()
    conn.close()


def test_daemon_stops_cleanly_on_sigterm(daemon):
    proc, *_ = daemon
    time.sleep(0.5)
    proc.process.send_signal(signal.SIGTERM)
    assert proc.process.wait(10) == 0


def test_a_goal_to_defend_that_is_not_a_goal_is_refused_by_name():
    """`--defend` takes yellow or skyblue; anything else stops the daemon before it starts, saying what it takes."""
    run = subprocess.run([sys.executable, "-m", "player", "--sim", "--no-camera", "--defend", "blue"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "dock on" not in run.stdout
    assert "argument --defend: invalid choice: 'blue'" in run.stderr
    assert "yellow" in run.stderr and "skyblue" in run.stderr
