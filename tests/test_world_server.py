"""The world server over real sockets on loopback, with a real Arena: claims and refusals, the lockstep, hostile
players, a player that goes away, and the station link (truth, commands)."""

from __future__ import annotations

import os
import socket
import time

import numpy as np
import pytest

from protocol.body_link import BODY_LINK_VERSION, MAX_FRAME, ROLE, BodyTargets, Claim, ClaimRefused
from protocol.codec import encode
from protocol.errors import ProtocolError
from protocol.framing import HEADER, Connection, ConnectionClosed, frame
from protocol.messages import Command, CommandResult, Error, Hello, JointTargets, Welcome, WorldTruth
from protocol.robot import NUM_JOINTS
from protocol.schema import PROTOCOL_VERSION
from sim.arena import ArenaConfig
from sim.server import WorldOptions
from tests.hostile import send_junk
from tests.waiting import wait_for
from tests.world_rig import STAND, RunningWorld, answer, next_frame

JUNK_MB = 64  # what a hostile player sends after an over-long header


@pytest.fixture
def world():
    with RunningWorld(ArenaConfig(red=2, blue=1, camera=False), WorldOptions(percepts="model")) as w:
        yield w


def robot_link(world: RunningWorld, colour: str, number: int):
    return next(r for r in world.server.status().robots if (r.colour, r.number) == (colour, number))


def closing_error(conn: Connection, timeout: float = 10.0) -> Error:
    """The Error that closes a link (frames before it skipped), then the link's end."""
    while True:
        msg = conn.receive(timeout).message
        if isinstance(msg, Error):
            with pytest.raises((ConnectionClosed, OSError)):
                while True:
                    conn.receive(timeout)
            return msg


# --- claims -----------------------------------------------------------------------------------------------


def test_a_claim_gets_the_robot_and_its_frames(world):
    conn, claimed = world.link(team=1, number=2)
    assert (claimed.colour, claimed.number, claimed.team, claimed.percepts) == ("red", 2, 1, "model")
    first = next_frame(conn)
    assert first.sensor.image is None and first.percepts is not None and first.lines is not None
    assert first.sensor.joints.shape == (NUM_JOINTS,)
    answer(conn, first)
    second = next_frame(conn)
    assert second.sensor.frame == first.sensor.frame + 1
    assert second.sensor.time == pytest.approx(first.sensor.time + 1 / 30, abs=0.005)
    conn.close()


@pytest.mark.parametrize(
    ("team", "number", "code", "names"),
    [(7, 1, "no_robot", "team 7"), (2, 3, "no_robot", "blue"), (1, 0, "no_robot", "red"), (1, 1, "claimed", "red 1")],
    ids=["unknown-team", "no-such-blue", "number-0", "claimed-already"],
)
def test_a_claim_the_world_cannot_grant_is_refused_naming_why(world, team, number, code, names):
    holder, _ = world.link(team=1, number=1)
    with pytest.raises(ClaimRefused, match=names) as refused:
        world.link(team=team, number=number)
    assert refused.value.code == code
    assert world.server.refused_claims == 1
    answer(holder, next_frame(holder))  # the holder is served on
    next_frame(holder)
    holder.close()


def opening(world: RunningWorld, role: str = ROLE) -> Connection:
    conn = Connection.connect("127.0.0.1", world.server.port, max_frame=MAX_FRAME)
    conn.send(Hello(PROTOCOL_VERSION, role, "pytest"))
    return conn


@pytest.mark.parametrize(
    ("first", "code"),
    [(Claim(BODY_LINK_VERSION + 1, 1, 1), "link_version"), (BodyTargets(0, STAND), "claim")],
    ids=["wrong-version", "no-claim"],
)
def test_a_wrong_opening_is_refused_with_an_error(world, first, code):
    conn = opening(world)
    assert isinstance(conn.receive(5).message, Welcome)
    conn.send(first)
    assert closing_error(conn).code == code
    wait_for(lambda: world.server.refused_claims == 1, what="the refusal counted")


def test_a_station_on_the_body_link_is_refused(world):
    conn = opening(world, role="station")
    error = closing_error(conn)
    assert error.code == "handshake" and "'body'" in error.text


def test_beyond_loopback_a_token_is_required_and_checked():
    with pytest.raises(ValueError, match="token"):
        RunningWorld(ArenaConfig(red=1, blue=0, camera=False), WorldOptions(host="0.0.0.0", percepts="model"))
    options = WorldOptions(percepts="model", token="s3cret")
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), options) as world:
        with pytest.raises(ProtocolError, match="token"):
            world.link(token="guess")
        conn, claimed = world.link(token="s3cret")
        assert claimed.colour == "red"
        conn.close()


# --- the lockstep ---------------------------------------------------------------------------------------


def test_the_world_waits_for_its_first_player():
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), WorldOptions(percepts="model")) as world:
        time.sleep(0.3)
        assert world.server.status().waiting and world.arena.frame == 0
        conn, claimed = world.link()
        assert claimed.frame == 0
        assert next_frame(conn).sensor.frame == 0
        conn.close()


def test_every_player_is_waited_for():
    """A frame advances only once both players answered the last one (the step timeout far away)."""
    options = WorldOptions(percepts="model", step_timeout=30.0, wait_players=2)
    with RunningWorld(ArenaConfig(red=2, blue=0, camera=False), options) as world:
        fast, _ = world.link(number=1)
        slow, _ = world.link(number=2)
        for _ in range(3):
            a, b = next_frame(fast), next_frame(slow)
            assert a.sensor.frame == b.sensor.frame
            answer(fast, a)
            with pytest.raises(TimeoutError):
                fast.receive(0.3)  # the world waits for the slow one
            answer(slow, b)
        next_frame(fast)  # the third answers are counted by then
        stats = {r.number: r for r in world.server.status().robots}
        assert stats[1].late == stats[2].late == 0 and stats[1].answered == stats[2].answered == 3


def test_a_slow_player_stalls_the_world_only_up_to_the_timeout_and_its_lateness_is_counted():
    options = WorldOptions(percepts="model", step_timeout=0.25, wait_players=2)
    with RunningWorld(ArenaConfig(red=2, blue=0, camera=False), options) as world:
        fast, _ = world.link(number=1)
        silent, _ = world.link(number=2)  # claims, reads nothing, answers nothing
        frames, started = [], time.monotonic()
        while len(frames) < 6:
            f = next_frame(fast, timeout=30)
            frames.append(f.sensor.frame)
            answer(fast, f)
        waited = time.monotonic() - started
        assert frames == list(range(frames[0], frames[0] + 6))  # the world went on without the silent one
        assert waited >= 5 * 0.25 * 0.9  # ... but gave it its timeout each frame
        stats = {r.number: r for r in world.server.status().robots}
        assert stats[2].late >= 5 and stats[2].answered == 0
        assert stats[1].late == 0
        silent.close()


def test_a_late_answer_still_drives_its_robot():
    """An answer that comes after the timeout is used at the next frame (the robot kept its last targets
    meanwhile): a late player is slowed, not ignored."""
    options = WorldOptions(percepts="model", step_timeout=0.1)
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), options) as world:
        conn, _ = world.link()
        f = next_frame(conn)
        time.sleep(0.4)
        crouch = JointTargets(np.tile(STAND.positions[0] * 0.5, (40, 1)))
        answer(conn, f, crouch)
        wait_for(lambda: world.arena.pending(world.arena.robots[0]) > 0, 10, "the late targets queued")
        assert robot_link(world, "red", 1).late >= 1
        conn.close()


# --- faults -----------------------------------------------------------------------------------------------


BAD_TARGETS = JointTargets(np.zeros((4, 5), np.float32))
NOT_FINITE = JointTargets(np.full((4, NUM_JOINTS), np.nan, np.float32))


@pytest.mark.parametrize(
    ("wire", "code"),
    [
        (frame(b"\x93\x01\x02"), "malformed"),  # msgpack, not a message
        (frame(os.urandom(300)), "malformed"),
        (HEADER.pack(MAX_FRAME + 1) + b"\x00" * 64, "framing"),
        (HEADER.pack(2**32 - 1), "framing"),
        (frame(encode(Claim(BODY_LINK_VERSION, 1, 1))), "unexpected"),
        (frame(encode(BodyTargets(0, BAD_TARGETS))), "targets"),
        (frame(encode(BodyTargets(0, NOT_FINITE))), "targets"),
    ],
    ids=["not-a-message", "random", "over-long", "huge", "wrong-type", "wrong-shape", "not-finite"],
)
def test_bad_input_closes_that_link_with_an_error_and_the_world_serves_on(world, wire, code):
    conn, _ = world.link(number=1)
    other, _ = world.link(number=2)
    next_frame(conn)
    conn.send_raw(wire)
    assert closing_error(conn).code == code
    wait_for(lambda: robot_link(world, "red", 1).refused == 1, what="the refusal counted")
    assert world.alive
    again, _ = world.link(number=1)  # the robot is free again, and frames flow
    for link in (again, other):
        answer(link, next_frame(link))
    next_frame(again)
    again.close()
    other.close()


def test_random_openings_never_crash_the_world(world):
    rng = np.random.default_rng(14)
    for _ in range(30):
        with socket.create_connection(("127.0.0.1", world.server.port), timeout=5) as sock:
            sock.sendall(rng.bytes(int(rng.integers(1, 400))))
            sock.shutdown(socket.SHUT_WR)
            try:
                while sock.recv(1 << 16):
                    pass
            except OSError:
                pass
    assert world.alive
    conn, claimed = world.link()
    assert claimed.colour == "red"
    next_frame(conn)
    conn.close()


def test_junk_after_a_bad_header_is_not_held(world):
    conn, _ = world.link()
    conn.send_raw(HEADER.pack(MAX_FRAME + 1))
    sent = send_junk(conn.send_raw, JUNK_MB)
    assert sent < JUNK_MB  # the world closed the link long before 64 MB
    assert world.alive


def test_a_flood_of_answers_keeps_only_the_latest(world):
    conn, _ = world.link()
    f = next_frame(conn)
    for _ in range(2000):
        answer(conn, f)
    conn.close()
    wait_for(lambda: not robot_link(world, "red", 1).claimed, what="the link closed")
    assert world.alive and robot_link(world, "red", 1).refused == 0


def test_a_robot_whose_player_left_is_held_and_claimed_again(world):
    conn, _ = world.link()
    answer(conn, next_frame(conn))
    conn.close()
    wait_for(lambda: not robot_link(world, "red", 1).claimed, what="the link closed")
    assert robot_link(world, "red", 1).held == "stand"
    frame_then = world.arena.frame
    wait_for(lambda: world.arena.frame > frame_then + 3, what="the world going on")  # others are waited for
    again, _ = world.link()
    answer(again, next_frame(again))
    assert robot_link(world, "red", 1).claims == 2
    again.close()


# --- the station link -------------------------------------------------------------------------------------


def command(station: Connection, name: str, **args: object) -> CommandResult:
    station.send(Command(1, name, args))
    while True:
        msg = station.receive(10).message
        if isinstance(msg, CommandResult):
            return msg


def truths(station: Connection, count: int) -> list[WorldTruth]:
    out: list[WorldTruth] = []
    while len(out) < count:
        msg = station.receive(10).message
        if isinstance(msg, WorldTruth):
            out.append(msg)
    return out


def test_the_station_link_streams_truth_and_obeys_its_commands():
    options = WorldOptions(percepts="model", wait_players=0)  # no player: the world runs at real time
    with RunningWorld(ArenaConfig(red=2, blue=1, camera=False), options) as world:
        station = world.station({WorldTruth.TYPE: 1000.0})
        first, second = truths(station, 2)
        assert second.frame > first.frame
        assert sorted((r.colour, r.number) for r in first.robots) == [("blue", 1), ("red", 1), ("red", 2)]
        assert all(not r.fallen for r in first.robots)

        assert command(station, "place_ball", x=1.0, y=0.5).ok
        ball = truths(station, 2)[-1].ball
        assert ball[:2] == pytest.approx((1.0, 0.5), abs=0.02)
        assert command(station, "place_robot", colour="blue", number=1, x=0.5, y=-1.0, theta=1.0).ok
        blue = next(r for r in truths(station, 2)[-1].robots if r.colour == "blue")
        assert (blue.pose.x, blue.pose.y) == pytest.approx((0.5, -1.0), abs=0.03)

        assert command(station, "hold", colour="red", number=1, mode="limp").ok
        assert robot_link(world, "red", 1).held == "limp"
        assert command(station, "release", colour="red", number=1).ok
        missing = command(station, "hold", colour="blue", number=4)
        assert not missing.ok and "blue" in missing.text
        wrong = command(station, "place_ball", x="left", y=0.0)
        assert not wrong.ok and "place_ball" in wrong.text
        assert command(station, "status").ok
        station.close()


def test_a_held_robot_ignores_its_player_until_released(world):
    station = world.station({})
    conn, _ = world.link()
    robot = world.arena.robots[0]
    assert command(station, "hold", colour="red", number=1).ok
    crouch = JointTargets(np.tile(STAND.positions[0] * 0.5, (40, 1)))
    for _ in range(3):
        answer(conn, next_frame(conn), crouch)
    assert world.arena.pending(robot) == 0  # held: its player's targets are not used
    assert command(station, "release", colour="red", number=1).ok
    for _ in range(3):
        answer(conn, next_frame(conn), crouch)
    wait_for(lambda: world.arena.pending(robot) > 0, what="targets used again")
    conn.close()
    station.close()


def test_in_real_time_the_world_keeps_to_the_wall_clock_and_a_player_that_does_not_read_loses_frames():
    options = WorldOptions(percepts="camera", realtime=True)
    with RunningWorld(ArenaConfig(red=1, blue=0), options) as world:
        conn, _ = world.link()  # claims, then neither reads nor answers
        wait_for(lambda: world.arena.frame > 0, 10, "the first frame")
        wall, simulated = time.monotonic(), world.arena.time
        wait_for(lambda: robot_link(world, "red", 1).dropped > 0, 60, "frames dropped for a player not reading")
        assert world.arena.time - simulated <= time.monotonic() - wall + 0.1  # never ahead of the wall clock
        red = robot_link(world, "red", 1)
        assert red.late > 0 and red.answered == 0
        conn.close()


def truth_run(seed: int, frames: int) -> dict[int, WorldTruth]:
    """The truth of each frame of a world at `seed` whose robot walks in place to the same targets, by frame."""
    squat = JointTargets(np.tile(STAND.positions[0] * 0.7, (4, 1)))
    with RunningWorld(ArenaConfig(red=1, blue=1, seed=seed, camera=False), WorldOptions(percepts="model")) as world:
        station = world.station({WorldTruth.TYPE: 1000.0})
        wait_for(lambda: world.server.station.wants(WorldTruth.TYPE), what="the subscription")  # before frame 0
        conn, _ = world.link()
        for k in range(frames):
            answer(conn, next_frame(conn), squat if k % 20 < 10 else STAND)
        seen: dict[int, WorldTruth] = {}
        while len(seen) < frames - 1:
            truth = station.receive(10).message
            if isinstance(truth, WorldTruth) and truth.frame < frames - 1:
                seen[truth.frame] = truth
        conn.close()
        station.close()
    return seen


def test_the_same_seed_and_players_give_the_same_truth_frame_by_frame():
    first, second = truth_run(2, 60), truth_run(2, 60)
    assert first.keys() == second.keys() and len(first) == 59
    assert all(encode(first[k]) == encode(second[k]) for k in first)  # byte for byte, as a recording has it
    assert first[58].robots[0].height != first[1].robots[0].height  # the robot did move
