"""The world server over real sockets on loopback, with a real Arena: claims and refusals, the lockstep, hostile
players, a player that goes away, and the station link (truth, commands)."""

from __future__ import annotations

import os
import socket
import time

import numpy as np
import pytest

from protocol.body_link import BODY_LINK_VERSION, MAX_FRAME, ROLE, BodyFrame, BodyTargets, Claim, ClaimRefused
from protocol.codec import decode, encode
from protocol.errors import ProtocolError
from protocol.framing import HEADER, Connection, ConnectionClosed, FrameReader, frame
from protocol.messages import Command, CommandResult, Error, Hello, JointTargets, Welcome, WorldTruth
from protocol.robot import NUM_JOINTS
from protocol.schema import PROTOCOL_VERSION
from sim.__main__ import parse_args
from sim.arena import ArenaConfig
from sim.server import LATE_RUN, MAX_OPENING_PER_HOST, WorldOptions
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


@pytest.mark.parametrize(
    ("token", "station_token", "names"),
    [(None, None, "--token"), ("s3cret", None, "--station-token"), ("s3cret", "s3cret", "of its own")],
    ids=["none", "no-station-token", "the-same-token"],
)
def test_beyond_loopback_both_links_need_tokens_of_their_own(token, station_token, names):
    with pytest.raises(ValueError, match=names):
        WorldOptions(host="0.0.0.0", percepts="model", token=token, station_token=station_token)
    WorldOptions(host="0.0.0.0", percepts="model", token="s3cret", station_token="0ther")  # both, apart: good


def test_the_body_token_and_the_station_token_each_open_their_own_link_only():
    options = WorldOptions(percepts="model", token="s3cret", station_token="0ther")
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), options) as world:
        for wrong in ("guess", "0ther"):  # the station's token does not claim a robot
            with pytest.raises(ProtocolError, match="token"):
                world.link(token=wrong)
        conn, claimed = world.link(token="s3cret")
        assert claimed.colour == "red"
        with pytest.raises(ProtocolError, match="token"):  # a player's token gets no truth, no referee's commands
            world.station({WorldTruth.TYPE: 30.0}, token="s3cret")
        station = world.station({WorldTruth.TYPE: 1000.0}, token="0ther")
        answer(conn, next_frame(conn))
        assert truths(station, 1)
        conn.close()
        station.close()


# --- the lockstep ---------------------------------------------------------------------------------------


def test_the_world_waits_for_its_first_player():
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), WorldOptions(percepts="model")) as world:
        time.sleep(0.3)
        assert world.server.status().waiting and world.arena.frame == 0
        conn, claimed = world.link()
        assert claimed.frame == 0
        assert next_frame(conn).sensor.frame == 0
        conn.close()


@pytest.mark.parametrize("pipeline", [True, False], ids=["pipelined", "exact"])
def test_every_player_is_waited_for(pipeline: bool):
    """A frame is sent only once both players answered the last one (the step timeout far away)."""
    options = WorldOptions(percepts="model", step_timeout=30.0, wait_players=2, pipeline=pipeline)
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


def test_a_silent_player_stalls_the_world_only_up_to_the_timeout_a_few_times_then_is_not_waited_for():
    timeout = 0.25  # s
    options = WorldOptions(percepts="model", step_timeout=timeout, wait_players=2)
    with RunningWorld(ArenaConfig(red=2, blue=0, camera=False), options) as world:
        fast, _ = world.link(number=1)
        silent, _ = world.link(number=2)  # claims, then neither reads nor answers
        frames, started = [], time.monotonic()
        while len(frames) < LATE_RUN + 20:
            f = next_frame(fast, timeout=30)
            frames.append(f.sensor.frame)
            answer(fast, f)
        waited = time.monotonic() - started
        assert frames == list(range(frames[0], frames[0] + len(frames)))  # the world went on without the silent one
        assert waited >= LATE_RUN * timeout * 0.9  # ... but gave it its timeout, LATE_RUN frames in a row
        stats = {r.number: r for r in world.server.status().robots}
        assert (stats[2].frames, stats[2].late, stats[2].answered) == (1, 1, 0)  # one frame in flight, never more
        assert stats[2].dropped >= len(frames) - 2 and stats[2].not_waited >= len(frames) - LATE_RUN - 1
        assert (stats[1].late, stats[1].dropped, stats[1].not_waited) == (0, 0, 0)

        # It answers its one frame at last: it gets the newest frame, and is waited for again.
        answer(silent, next_frame(silent))
        newest = next_frame(silent)  # read, not answered yet
        assert newest.sensor.frame >= frames[-1]
        f = next_frame(fast)
        answer(fast, f)
        while f.sensor.frame < newest.sensor.frame:
            f = next_frame(fast)
            answer(fast, f)
        with pytest.raises(TimeoutError):
            fast.receive(timeout / 2)  # the world waits for the other one's answer again
        answer(silent, newest)
        assert next_frame(fast).sensor.frame > newest.sensor.frame  # the world went on (the answer late, under load)
        fast.close()
        silent.close()


@pytest.mark.parametrize("realtime", [True, False], ids=["realtime", "lockstep-slower-than-the-timeout"])
def test_a_slow_player_reads_the_newest_frame_never_a_queue_of_old_ones(realtime):
    """The player takes 0.2 s a frame (six camera frames; in lockstep twice the timeout): no second frame is in
    flight while it works, and the frame it gets next is the world's newest: its frame numbers jump forward."""
    work = 0.2  # s
    options = WorldOptions(percepts="model", realtime=realtime, step_timeout=0.1)
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), options) as world:
        conn, _ = world.link()
        f = next_frame(conn)
        read = [f.sensor.frame]
        for _ in range(8):
            with pytest.raises(TimeoutError):
                conn.receive(work)  # the player works: nothing more is sent meanwhile
            now = world.arena.frame - 1  # the newest frame the world has made
            answer(conn, f)
            f = next_frame(conn)
            assert f.sensor.frame >= now, (f.sensor.frame, now)  # no older frame waited for it
            read.append(f.sensor.frame)
        assert all(b - a >= 2 for a, b in zip(read, read[1:])), read  # frames lost, not queued
        red = robot_link(world, "red", 1)
        assert red.frames == len(read) and red.dropped >= len(read) - 1
        if not realtime:  # every answer came after the timeout: each counted late
            assert red.late >= len(read) - 1 and red.answered == 0
        conn.close()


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


def test_after_targets_it_refuses_the_link_gets_no_further_frame_only_the_error(world):
    """The link is unlisted on the world's thread before the farewell: the next frame does not go out on it."""
    conn, _ = world.link(number=1)
    for _ in range(5):  # the race, if any, has a few chances
        answer(conn, next_frame(conn))
    bad = next_frame(conn)
    answer(conn, bad, NOT_FINITE)
    while not isinstance(msg := conn.receive(10.0).message, Error):
        assert not (isinstance(msg, BodyFrame) and msg.sensor.frame > bad.sensor.frame), "a frame after the refusal"
    assert msg.code == "targets"
    conn.close()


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


def test_a_flood_of_answers_keeps_only_the_latest():
    """2000 answers to one frame: one of them is used (one answer's motion frames queued, not 2000 answers'),
    counted once; the link and the world serve on."""
    rows = 40  # motion frames in each flooding answer
    crouch = JointTargets(np.tile(STAND.positions[0] * 0.5, (rows, 1)))
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), WorldOptions(percepts="model", step_timeout=30)) as w:
        robot = w.arena.robots[0]
        conn, _ = w.link()
        f = next_frame(conn)
        conn.send_raw(b"".join(frame(encode(BodyTargets(f.sensor.frame, crouch))) for _ in range(2000)))
        answer(conn, next_frame(conn), STAND)  # after the flood on the wire: the latest answer to that frame
        next_frame(conn)  # the world waits for this one's answer: the arena's queue holds still
        assert 0 < w.arena.pending(robot) <= rows  # one flooding answer queued (less what ran), never two
        red = robot_link(w, "red", 1)
        assert (red.answered, red.late, red.refused, red.claimed) == (2, 0, 0, True)
        conn.close()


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


@pytest.mark.parametrize("pipeline", [True, False], ids=["pipelined", "exact"])
def test_a_placed_robot_does_not_execute_an_answer_to_a_frame_from_before_the_move(pipeline: bool):
    """Pipelined, the answer to the frame sent before a placement is taken after it: it is not used (the robot
    stands where it was put). In the exact lockstep that frame's answer was written before the placement (which
    drops it) and the next answer, to a frame after the move, drives the robot."""
    options = WorldOptions(percepts="model", step_timeout=30.0, pipeline=pipeline)
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), options) as world:
        station = world.station({})
        conn, _ = world.link()
        first = next_frame(conn)
        if pipeline:  # the next frame made before the command comes (the world then waits for the answer)
            wait_for(lambda: world.arena.frame > first.sensor.frame + 1, 10, "the next frame made")
        station.send(Command(1, "place_robot", {"colour": "red", "number": 1, "x": 0.5, "y": 0.5}))
        time.sleep(0.3)  # the command waits at the station link while the world waits for the answer
        answer(conn, first)
        crouch = JointTargets(np.tile(STAND.positions[0] * 0.5, (40, 1)))
        answer(conn, next_frame(conn), crouch)  # pipelined: to the frame made before the placement was served
        next_frame(conn)  # the world now waits for this one's answer: its queue stands still
        assert world.arena.pending(world.arena.robots[0]) == (0 if pipeline else 36)
        conn.close()
        station.close()


def test_a_late_answer_to_a_frame_from_before_a_placement_is_not_used():
    """An answer that comes frames after the placement, to a frame sent before it, is from before the move."""
    options = WorldOptions(percepts="model", step_timeout=0.05)
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), options) as world:
        station = world.station({})
        conn, _ = world.link()
        before = next_frame(conn)
        assert command(station, "place_robot", colour="red", number=1, x=0.5, y=0.5).ok
        time.sleep(0.3)  # a few frames go by, each waiting for the answer in vain
        crouch = JointTargets(np.tile(STAND.positions[0] * 0.5, (40, 1)))
        answer(conn, before, crouch)
        next_frame(conn)  # sent after the world took the late answer (pipelined: in the same turn)
        assert world.arena.pending(world.arena.robots[0]) == 0
        conn.close()
        station.close()


def test_a_player_late_on_its_last_frame_has_no_frame_prepared_ahead_for_nothing():
    """Pipelined, a link late on the frame before is not prepared ahead: each frame dropped while its player
    thinks costs no render (counted: prepared_unsent)."""
    options = WorldOptions(percepts="model", step_timeout=0.05)
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=False), options) as world:
        conn, _ = world.link()
        for _ in range(6):
            f = next_frame(conn)
            time.sleep(0.12)  # late: the world has moved on
            answer(conn, f)
        stats = world.server.stats[world.arena.robots[0]]
        assert stats.dropped >= 5, stats
        assert stats.prepared_unsent <= 1, stats  # the first late frame only
        conn.close()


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
        wait_for(lambda: robot_link(world, "red", 1).dropped > 3, 60, "frames dropped for a player not reading")
        assert world.arena.time - simulated <= time.monotonic() - wall + 0.1  # never ahead of the wall clock
        red = robot_link(world, "red", 1)
        assert (red.frames, red.late, red.answered) == (1, 1, 0)  # one frame in flight: it has not read it
        conn.close()


def truth_run(seed: int, frames: int, pipeline: bool = True) -> tuple[dict[int, WorldTruth], list[BodyFrame]]:
    """A world at `seed` with two players, each walking in place to its own targets: the truth of each frame, by
    frame, and the frames the first player read."""
    squat = JointTargets(np.tile(STAND.positions[0] * 0.7, (4, 1)))
    options = WorldOptions(percepts="model", wait_players=2, step_timeout=30.0, pipeline=pipeline)
    with RunningWorld(ArenaConfig(red=1, blue=1, seed=seed, camera=False), options) as world:
        station = world.station({WorldTruth.TYPE: 1000.0})
        wait_for(lambda: world.server.station.wants(WorldTruth.TYPE), what="the subscription")  # before frame 0
        red, _ = world.link(team=1)
        blue, _ = world.link(team=2)
        read: list[BodyFrame] = []
        for k in range(frames):
            f = next_frame(red)
            read.append(f)
            answer(red, f, squat if k % 20 < 10 else STAND)
            answer(blue, next_frame(blue), STAND if k % 14 < 7 else squat)
        seen: dict[int, WorldTruth] = {}
        while len(seen) < frames - 1:
            truth = station.receive(10).message
            if isinstance(truth, WorldTruth) and truth.frame < frames - 1:
                seen[truth.frame] = truth
        assert sum(r.late + r.dropped for r in world.server.status().robots) == 0
        red.close()
        blue.close()
        station.close()
    return seen, read


@pytest.mark.parametrize("pipeline", [True, False], ids=["pipelined", "exact"])
def test_the_same_seed_and_players_give_the_same_truth_frame_by_frame(pipeline: bool):
    (first, first_read), (second, second_read) = truth_run(2, 60, pipeline), truth_run(2, 60, pipeline)
    assert first.keys() == second.keys() and len(first) == 59
    assert all(encode(first[k]) == encode(second[k]) for k in first)  # byte for byte, as a recording has it
    assert first[58].robots[0].height != first[1].robots[0].height  # the robot did move
    assert first[58].robots[1].height != first[1].robots[1].height  # both did
    assert [encode(f) for f in first_read] == [encode(f) for f in second_read]  # and so did what it sensed


def test_another_seed_gives_other_senses():
    """The seed enters only where noise does (the accelerometer, the sensor model, images: sim/arena.py), and these
    players do not act on what they sense, so the truth is the same; what they sense differs."""
    (first, first_read), (other, other_read) = truth_run(2, 30), truth_run(5, 30)
    assert all(encode(first[k]) == encode(other[k]) for k in first)  # physics has no noise of its own
    same = [np.array_equal(a.sensor.accel, b.sensor.accel) for a, b in zip(first_read, other_read)]
    assert not any(same)
    assert [f.percepts for f in first_read] != [f.percepts for f in other_read]


def test_the_status_says_where_a_frame_goes():
    """WorldStatus.stage_ms: the world thread's CPU per frame in each stage, the wall time it waited and the other
    threads' CPU; a player that takes 50 ms a frame is waited for, the world's own work shows in its stages."""
    think = 0.05  # s the player takes per frame
    with RunningWorld(ArenaConfig(red=1, blue=0, camera=True), WorldOptions(percepts="camera")) as world:
        conn, _ = world.link()
        started = time.monotonic()
        while time.monotonic() - started < 2.5:  # two statuses at least (one a second)
            f = next_frame(conn)
            time.sleep(think)
            answer(conn, f)
        stages = world.server.status().stage_ms
        conn.close()
    assert stages is not None and {"physics", "cameras", "sensing", "encoding", "sending", "answers"} <= set(stages)
    assert all(ms >= 0 for ms in stages.values()), stages
    assert stages["cameras"] > 0 and stages["physics"] > 0  # drawing and stepping take CPU
    assert stages["waiting"] > 0, stages  # the world waited for its slow player


# --- the world's options ----------------------------------------------------------------------------------


def test_by_default_the_world_waits_for_every_robot_placed_and_never_for_more(capsys):
    assert parse_args(["--red", "3", "--blue", "2"]).wait_players == 5
    assert parse_args(["--red", "3", "--blue", "2", "--wait-players", "0"]).wait_players == 0
    with pytest.raises(SystemExit) as refused:
        parse_args(["--red", "1", "--blue", "0", "--wait-players", "2"])
    assert refused.value.code == 2 and "--wait-players 2" in capsys.readouterr().err
    with pytest.raises(ValueError, match="wait_players: 3 .* 2 robots"):
        RunningWorld(ArenaConfig(red=1, blue=1, camera=False), WorldOptions(percepts="model", wait_players=3))


# --- openings: peers that never claim -----------------------------------------------------------------------


def idle_from(host: str, port: int) -> socket.socket:
    """A connection from `host` (a loopback address of its own) that never says a word."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind((host, 0))
    sock.connect(("127.0.0.1", port))
    return sock


def refused_with(sock: socket.socket) -> str:
    """The code of the Error a connection was refused with at once ("" if it is served: open, or closed silently
    at the Hello deadline)."""
    sock.settimeout(0.05)
    try:
        wire = sock.recv(1 << 16)
    except TimeoutError:
        return ""
    if not wire:
        return ""
    (payload,) = FrameReader(MAX_FRAME).feed(wire)
    error = decode(payload).message
    assert isinstance(error, Error), error
    return error.code


def test_idle_openings_cannot_take_the_places_of_players_that_claim(world):
    """An attacker on 127.0.0.2 keeps opening silent connections: only MAX_OPENING_PER_HOST of them are served
    at a time (each closed after the Hello deadline), the rest refused busy at once, counted; players from
    elsewhere claim and re-claim their robots meanwhile, and frames flow."""
    port = world.server.port
    holder, _ = world.link(number=1)
    attackers: list[socket.socket] = []
    for _ in range(3):  # each wave outlives the Hello deadline, and the attacker opens again, as it would
        wave = [idle_from("127.0.0.2", port) for _ in range(8)]
        attackers += wave
        time.sleep(0.3)  # the world has accepted them all (and refused most at once)
        codes = [refused_with(s) for s in wave]
        assert codes.count("") == MAX_OPENING_PER_HOST and codes.count("busy") == 8 - MAX_OPENING_PER_HOST, codes
        player, claimed = world.link(number=2)  # from 127.0.0.1: room for it, attack or not
        assert claimed.number == 2
        for conn in (holder, player):
            answer(conn, next_frame(conn))
        player.close()
        wait_for(lambda: not robot_link(world, "red", 2).claimed, what="the link closed")
        wait_for(lambda: world.server.body_server.connections <= 1, 5, "the attacker's openings closed")
    status = world.server.status()
    assert status.busy == 3 * (8 - MAX_OPENING_PER_HOST)
    assert status.openings_lost >= 3 * MAX_OPENING_PER_HOST  # silent past the deadline, counted
    assert robot_link(world, "red", 1).claimed and world.alive
    for s in attackers:
        s.close()
    holder.close()
