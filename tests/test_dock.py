"""The Dock over real TCP on loopback: handshake, subscriptions, rates, drops, bad input, and what an
attacker can do to it (over-long frames, a flood of commands, too many stations)."""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
import tracemalloc

import msgpack
import numpy as np
import pytest

from player.commands import CommandTable
from player.dock import DEFAULT_MAX_STATIONS, Dock, Station
from protocol.codec import encode
from protocol.errors import TEXT_CHARS, ProtocolError
from protocol.framing import HEADER, Connection, ConnectionClosed, Outgoing, frame
from protocol.messages import (
    CameraImage,
    Command,
    CommandResult,
    Error,
    Odometry,
    PlayerStatus,
    Pose2D,
    Subscribe,
    TextLog,
    Welcome,
)
from protocol.schema import PROTOCOL_VERSION
from protocol.tcp_server import CommandInbox, Outbox
from tests.hostile import MB, send_junk, trickle
from tests.rigs import refereed_player
from tests.running_core import RunningCore
from tests.scheduling import policies, require_batch_scheduling
from tests.waiting import wait_for

JUNK_MB = 64  # what a hostile station sends after an over-long header


@pytest.fixture
def dock():
    d = Dock(name="test", team=3, number=2, streams=("camera_image", "odometry", "text_log"),
             commands=("ping",), port=0)
    d.start()
    yield d
    d.stop()


def connect(dock: Dock, token: str | None = None) -> tuple[Connection, Welcome]:
    conn = Connection.connect("127.0.0.1", dock.port)
    welcome = conn.client_handshake("station", "pytest", token)
    return conn, welcome


def test_handshake_welcome_names_the_player(dock):
    conn, welcome = connect(dock)
    assert isinstance(welcome, Welcome)
    assert (welcome.protocol_version, welcome.team, welcome.number) == (PROTOCOL_VERSION, 3, 2)
    assert "camera_image" in welcome.streams and welcome.commands == ("ping",)
    conn.close()


def test_subscribed_stream_arrives_and_unsubscribed_does_not(dock):
    conn, _ = connect(dock)
    conn.send(Subscribe({"odometry": 1000.0}))
    wait_for(lambda: dock.wants("odometry"))
    assert not dock.wants("camera_image")
    dock.publish(CameraImage(0.0, 0, np.zeros((2, 2, 3), np.uint8)))
    dock.publish(Odometry(1.5, Pose2D(1.0, 2.0, 0.5)))
    env = conn.receive(timeout=2.0)
    assert env.message == Odometry(1.5, Pose2D(1.0, 2.0, 0.5))
    assert abs(env.t - time.time()) < 1.0  # envelope t is the player's wall clock
    conn.close()


def test_rate_limit_caps_messages_per_second(dock):
    conn, _ = connect(dock)
    conn.send(Subscribe({"odometry": 5.0}))
    wait_for(lambda: dock.wants("odometry"))
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        dock.publish(Odometry(0.0, Pose2D(0.0, 0.0, 0.0)))
        time.sleep(0.002)
    got = 0
    while True:
        try:
            conn.receive(timeout=0.3)
            got += 1
        except TimeoutError:
            break
    assert 3 <= got <= 7  # about 5 in one second, not the ~400 published
    conn.close()


def test_event_streams_are_never_thinned(dock):
    conn, _ = connect(dock)
    conn.send(Subscribe({"text_log": 1.0}))
    wait_for(lambda: dock.wants("text_log"))
    for i in range(20):
        dock.publish(TextLog(0.0, "INFO", "t", f"line {i}"))
    texts = [conn.receive(timeout=2.0).message.text for _ in range(20)]
    assert texts == [f"line {i}" for i in range(20)]
    conn.close()


def test_a_frames_messages_published_together_arrive_in_order_as_each_stream_is_due(dock):
    """publish_all (a frame's monitors in one go) is publish of each message in turn: in order, each stream at
    most at its rate (its second message of a batch is not due), events all, unsubscribed streams none."""
    conn, _ = connect(dock)
    conn.send(Subscribe({"odometry": 5.0, "text_log": 1.0}))
    wait_for(lambda: dock.wanted(("odometry", "text_log", "camera_image")) == {"odometry", "text_log"})
    image = CameraImage(0.0, 0, np.zeros((2, 2, 3), np.uint8))
    odometry = [Odometry(float(i), Pose2D(float(i), 0.0, 0.0)) for i in range(2)]
    logs = [TextLog(0.0, "INFO", "t", f"line {i}") for i in range(2)]
    dock.publish_all([logs[0], image, odometry[0], odometry[1], logs[1]])
    got = [conn.receive(timeout=2.0).message for _ in range(3)]
    assert got == [logs[0], odometry[0], logs[1]]
    assert dock.wanted(("odometry", "text_log")) == {"text_log"}  # odometry was sent just now: not due at 5 Hz
    with pytest.raises(TimeoutError):
        conn.receive(timeout=0.3)
    conn.close()


def test_stalled_station_loses_frames_and_never_blocks_publish(dock):
    sock = socket.create_connection(("127.0.0.1", dock.port))
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    conn = Connection(sock)
    conn.client_handshake("station")
    conn.send(Subscribe({"camera_image": 10000.0}))
    wait_for(lambda: dock.wants("camera_image"))
    image = np.zeros((160, 208, 3), np.uint8)
    started = time.monotonic()
    for i in range(400):  # 40 MB that the station never reads
        dock.publish(CameraImage(float(i), i, image))
        time.sleep(0.0005)  # the rate check uses a clock; give it distinct ticks
    assert time.monotonic() - started < 5.0  # publish never waited for the station
    wait_for(lambda: dock.dropped > 0)
    conn.close()


def test_wrong_token_is_refused_with_a_reason():
    d = Dock(name="t", team=1, number=1, streams=(), commands=(), port=0, token="secret")
    d.start()
    try:
        conn = Connection.connect("127.0.0.1", d.port)
        with pytest.raises(ProtocolError, match="token"):
            conn.client_handshake("station", token="wrong")
        conn.close()
        good = Connection.connect("127.0.0.1", d.port)
        assert isinstance(good.client_handshake("station", token="secret"), Welcome)
        good.close()
    finally:
        d.stop()


def test_beyond_loopback_requires_a_token():
    with pytest.raises(ValueError, match="token"):
        Dock(name="t", team=1, number=1, streams=(), commands=(), host="0.0.0.0", port=0)


def test_malformed_message_is_answered_and_link_survives(dock):
    conn, _ = connect(dock)
    conn.send_raw(frame(b"\xc1garbage"))
    reply = conn.receive(timeout=2.0).message
    assert isinstance(reply, Error) and reply.code == "malformed"
    conn.send(Subscribe({"nonexistent": 1.0}))
    reply = conn.receive(timeout=2.0).message
    assert isinstance(reply, Error) and "nonexistent" in reply.text
    conn.send(Command(7, "ping"))
    wait_for(lambda: len(dock._server.inbox) > 0)
    ((station, command),) = dock.take_commands()
    assert command == Command(7, "ping")
    conn.close()


def test_a_flood_of_malformed_messages_is_each_answered_but_logged_sparingly(dock, caplog):
    conn, _ = connect(dock)
    with caplog.at_level(logging.WARNING, "player.dock"):
        conn.send_raw(frame(b"\xc1garbage") * 100)
        replies = [conn.receive(timeout=2.0).message for _ in range(100)]
        assert all(isinstance(r, Error) and r.code == "malformed" for r in replies)
        conn.send(Error("framing", "the station did not like something"))  # logged, never answered
        conn.send(Subscribe({"nonexistent": 1.0}))
        assert conn.receive(timeout=2.0).message.code == "unknown_stream", "the station's Error got no answer"
    malformed = [r for r in caplog.records if "malformed" in r.getMessage()]
    assert len(malformed) == 7, "the 1st, 2nd, 4th ... 64th: a flood does not flood the log"
    assert "(64 malformed so far)" in malformed[-1].getMessage()
    assert "refused something: framing: the station did not like something" in caplog.text
    conn.close()


def test_vanished_station_is_removed(dock):
    conn, _ = connect(dock)
    wait_for(lambda: dock.station_count == 1)
    conn.sock.close()
    wait_for(lambda: dock.station_count == 0)


def test_several_stations_at_once(dock):
    conns = [connect(dock)[0] for _ in range(3)]
    for c in conns:
        c.send(Subscribe({"odometry": 1000.0}))
    wait_for(lambda: dock.station_count == 3 and all(st.rates for st in dock._server.peers()))
    dock.publish(Odometry(2.0, Pose2D(0.0, 0.0, 0.0)))
    for c in conns:
        assert c.receive(timeout=2.0).message.time == 2.0
        c.close()


# --- a hostile station ---------------------------------------------------------------------


def test_an_overlong_header_closes_the_link_with_the_reason_and_memory_stays_bounded(dock):
    conn, _ = connect(dock)
    tracemalloc.start()
    try:
        conn.send_raw(HEADER.pack(1 << 31))
        send_junk(conn.send_raw, JUNK_MB)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 8 * MB, f"the player held {peak / MB:.0f} MB of a station's junk"
    reply = conn.receive(timeout=5.0).message
    assert isinstance(reply, Error) and reply.code == "framing"
    assert f"{1 << 31} bytes" in reply.text and "maximum" in reply.text and "closing" in reply.text
    with pytest.raises(ConnectionClosed):
        conn.receive(timeout=5.0)
    wait_for(lambda: dock.station_count == 0, what="the station is gone")


def pings(first_id: int, count: int) -> bytes:
    """`count` framed ping commands with ids from `first_id`, to be sent at once."""
    return b"".join(frame(encode(Command(i, "ping"), i)) for i in range(first_id, first_id + count))


def results(conn: Connection, count: int) -> list[CommandResult]:
    """The next `count` command results on `conn` (other messages skipped)."""
    out: list[CommandResult] = []
    while len(out) < count:
        msg = conn.receive(timeout=5.0).message
        if isinstance(msg, CommandResult):
            out.append(msg)
    return out


def test_a_flood_of_commands_gets_every_one_answered_or_refused_busy_and_counted(dock):
    conn, _ = connect(dock)
    conn.send_raw(pings(1, 600))  # the dock keeps 256 for the Core (not running here): 344 are busy
    busy = results(conn, 344)
    assert all(not r.ok and r.text.startswith("busy:") and "256" in r.text for r in busy)
    assert dock.refused == 344
    waiting = dock.take_commands()
    assert len(waiting) == 256
    for station, command in waiting:
        dock.reply(station, CommandResult(command.id, True, "pong"))
    answered = results(conn, 256)
    assert all(r.ok for r in answered)
    assert sorted(r.id for r in busy + answered) == list(range(1, 601)), "each command answered exactly once"
    conn.close()


def reader_waits_until_the_writer_runs(box: Outbox[str]) -> list[list[str]]:
    """Assert that the peer's reader waits while the answers in `box` are unsent and reads on once a writer has
    taken them; the batches the writer sent."""
    reader_waited = threading.Event()
    threading.Thread(target=lambda: box.wait_for_room() and reader_waited.set(), daemon=True).start()
    assert not reader_waited.wait(0.2), "answers unsent: the peer's reader waits"
    sent: list[list[str]] = []
    writer = threading.Thread(target=box.run, args=(sent.append,), daemon=True)
    writer.start()
    assert reader_waited.wait(2.0), "once the writer has them, the reader reads on"
    box.close()
    writer.join(2.0)
    return sent


def test_an_outbox_drops_old_monitor_data_never_answers_and_holds_the_reader_while_answers_wait():
    box: Outbox[str] = Outbox(2, len, answers=2)
    for item in ("post 1", "answer 1", "post 2", "post 3", "answer 2"):
        (box.answer if item.startswith("answer") else box.post)(item)
    assert box.dropped == 1
    sent = reader_waits_until_the_writer_runs(box)
    assert sent == [["answer 1", "post 2", "post 3", "answer 2"]], "in order, the oldest post gone"


def test_player_status_counts_the_refused_commands():
    rig = RunningCore(camera=False)  # the dock listens; the Core starts with the block
    conn = rig.station({})
    conn.send_raw(pings(1, 600))
    wait_for(lambda: rig.dock.refused == 344, what="344 commands refused before the Core takes any")
    with rig:
        got = results(conn, 600)
        assert sum(not r.ok for r in got) == 344 and sorted(r.id for r in got) == list(range(1, 601))
        conn.send(Subscribe({PlayerStatus.TYPE: 10.0}))
        while not isinstance(status := conn.receive(timeout=5.0).message, PlayerStatus):
            pass
        assert status.refused == 344
    conn.close()


def test_a_station_beyond_the_cap_is_refused_with_an_error_naming_it(dock, caplog):
    stations = [connect(dock)[0] for _ in range(DEFAULT_MAX_STATIONS)]
    wait_for(lambda: dock.station_count == DEFAULT_MAX_STATIONS)
    extra = Connection.connect("127.0.0.1", dock.port)
    with caplog.at_level(logging.WARNING, "protocol.tcp_server"):
        with pytest.raises(ProtocolError, match=f"handshake refused: full: .*at most {DEFAULT_MAX_STATIONS} stations"):
            extra.client_handshake("station", "ninth")
        extra.close()
        wait_for(lambda: "dock refused" in caplog.text, what="a log line on the refusal")
    assert f"at most {DEFAULT_MAX_STATIONS}" in caplog.text
    assert dock.station_count == DEFAULT_MAX_STATIONS
    stations.pop().close()  # a place comes free: the next station gets in
    wait_for(lambda: dock.station_count == DEFAULT_MAX_STATIONS - 1)
    stations.append(connect(dock)[0])
    for conn in stations:
        conn.close()


def test_the_player_takes_its_cap_from_the_command_line():
    with refereed_player("--max-stations", "1") as player:
        first = Connection.connect("127.0.0.1", player.port)
        assert isinstance(first.client_handshake("station", "first"), Welcome)
        second = Connection.connect("127.0.0.1", player.port)
        with pytest.raises(ProtocolError, match="full: the player takes at most 1 station at once"):
            second.client_handshake("station", "second")
        second.close()
        first.close()


def test_sequence_numbers_count_up_on_each_link(dock):
    links = [connect(dock)[0] for _ in range(2)]
    for conn in links:
        conn.send(Subscribe({"odometry": 1000.0}))
        conn.send(Command(1, "ping"))
    wait_for(lambda: len(dock._server.inbox) == 2 and all(st.rates for st in dock._server.peers()))
    for station, command in dock.take_commands():
        dock.reply(station, CommandResult(command.id, True))
    for k in range(3):
        dock.publish(Odometry(float(k), Pose2D(0.0, 0.0, 0.0)))
        time.sleep(0.002)  # the rate check needs distinct ticks
    for conn in links:
        seqs = [conn.receive(timeout=2.0).seq for _ in range(4)]
        assert seqs == [1, 2, 3, 4], "after the Welcome (seq 0), one more per message on this link"
        conn.close()


# --- what a station's own bytes can cost ----------------------------------------------------


def unknown_type(name: str) -> bytes:
    """A framed message of an unknown type named `name` (the dock answers it with an Error quoting the name)."""
    return frame(msgpack.packb({"type": name, "seq": 0, "t": 0.0, "body": {}}))


def the_station(dock: Dock) -> Station:
    """The one station the dock serves (it joins the list just after sending its Welcome)."""
    wait_for(lambda: len(dock._server.peers()) == 1, what="the station listed")
    return dock._server.peers()[0]


def test_a_station_sending_megabyte_type_names_and_never_reading_costs_a_few_mb_and_gets_short_errors(dock):
    conn, _ = connect(dock)
    station = the_station(dock)
    junk = unknown_type("x" * MB)
    tracemalloc.start()
    try:
        for _ in range(64):  # each answered, none read: what waits for the station is what its answers weigh
            conn.send_raw(junk)
        wait_for(lambda: station.faults.get("malformed") == 64, 10.0, "every message read and answered")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 8 * MB, f"the player held {peak / MB:.0f} MB of answers echoing a station's names"
    for _ in range(64):
        error = conn.receive(timeout=5.0).message
        assert isinstance(error, Error) and error.code == "malformed"
        assert error.text.startswith("unknown message type 'xxx") and "..." in error.text and len(error.text) < 200
    conn.close()


def test_an_echo_beyond_the_links_frame_is_answered_short_and_the_link_stays_up():
    d = Dock(name="t", team=1, number=1, streams=(), commands=("ping",), port=0, max_frame=8192)
    d.start()
    try:
        conn, _ = connect(d)
        conn.send_raw(unknown_type("y" * 8150))  # fits a frame of 8192 bytes; its echo would not
        error = conn.receive(timeout=3.0).message
        assert isinstance(error, Error) and error.code == "malformed" and len(error.text) < 200
        conn.send(Command(1, "ping"))
        wait_for(lambda: len(d._server.inbox) == 1, what="the link reads on")
        conn.close()
    finally:
        d.stop()


def test_answers_waiting_for_a_peer_are_bounded_by_bytes_as_well_as_by_number():
    box: Outbox[str] = Outbox(8, len, answers=100, answer_bytes=10)
    box.answer("123456")
    assert box.wait_for_room(), "6 bytes wait: room"
    box.answer("7890")
    assert reader_waits_until_the_writer_runs(box) == [["123456", "7890"]]


def test_a_command_answer_quotes_a_huge_name_or_argument_briefly():
    table = CommandTable()  # ping and the unknown need no Core
    for command in (Command(1, "z" * MB), Command(2, "ping", {"w" * MB: 1})):
        result = table.execute(command)
        assert not result.ok and len(result.text) <= TEXT_CHARS + 10, len(result.text)
    busy = CommandInbox[str]("dock", length=0).offer("station", Command(3, "z" * MB))
    assert busy is not None and not busy.ok and len(busy.text) < 300


def test_a_trickling_peer_beyond_the_cap_does_not_hold_up_the_next_station():
    d = Dock(name="t", team=1, number=1, streams=(), commands=(), port=0, max_stations=1)
    d.start()
    stop = threading.Event()
    try:
        first, _ = connect(d)
        over = socket.create_connection(("127.0.0.1", d.port))
        trickle(over, stop)  # refused on the accept thread, it keeps sending a byte every 0.1 s
        wait_for(lambda: d._server.refused == 1, what="the peer beyond the cap is refused")
        first.close()  # a place comes free
        wait_for(lambda: d.station_count == 0, what="the first station gone")
        second = Connection.connect("127.0.0.1", d.port)
        assert isinstance(second.client_handshake("station", timeout=2.0), Welcome), "the accept thread is free"
        second.close()
        over.close()
    finally:
        stop.set()
        d.stop()


def test_a_peer_that_never_finishes_its_hello_is_closed_at_the_handshake_deadline():
    d = Dock(name="t", team=1, number=1, streams=(), commands=(), port=0, handshake_timeout=0.5)
    d.start()
    stop = threading.Event()
    try:
        sock = socket.create_connection(("127.0.0.1", d.port))
        sock.sendall(HEADER.pack(100))  # a Hello of 100 bytes announced, then a byte every 0.1 s: never complete
        trickle(sock, stop)
        wait_for(lambda: d.station_count == 1, what="the peer holds a place")
        started = time.monotonic()
        wait_for(lambda: d.station_count == 0, 3.0, "the peer closed at the handshake deadline")
        assert time.monotonic() - started < 1.5
        sock.close()
    finally:
        stop.set()
        d.stop()


def test_the_station_count_is_what_the_cap_counts():
    d = Dock(name="t", team=1, number=1, streams=(), commands=(), port=0, max_stations=1)
    d.start()
    try:
        silent = socket.create_connection(("127.0.0.1", d.port))  # connected, no Hello yet: it holds the place
        wait_for(lambda: d.station_count == 1, what="a station in its handshake is counted, as the cap counts it")
        extra = Connection.connect("127.0.0.1", d.port)
        with pytest.raises(ProtocolError, match="full"):
            extra.client_handshake("station")
        extra.close()
        silent.close()
        wait_for(lambda: d.station_count == 0, what="the place comes free")
        for _ in range(20):  # below the cap, the next station gets in: every time, not just mostly
            conn, _ = connect(d)
            conn.close()
            wait_for(lambda: d.station_count == 0)
    finally:
        d.stop()


def test_a_writer_that_fails_drops_its_station(dock):
    conn, _ = connect(dock)
    station = the_station(dock)
    station.outbox.post(Outgoing("odometry", 0.0, b"\x00" * (dock.max_frame + 1)))  # no frame holds it
    wait_for(lambda: dock.station_count == 0 and not dock._server.peers(), what="the station dropped with its writer")
    with pytest.raises(ConnectionClosed):
        conn.receive(timeout=3.0)


def test_the_framing_error_reaches_a_station_whose_window_is_full(dock):
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before connecting: a small window
    sock.connect(("127.0.0.1", dock.port))
    conn = Connection(sock)
    conn.client_handshake("station")
    conn.send(Subscribe({"camera_image": 1000.0}))
    wait_for(lambda: dock.wants("camera_image"))
    station = the_station(dock)
    station.conn.sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)  # the dock's kernel takes it all
    dock.publish(CameraImage(0.0, 0, np.zeros((160, 208, 3), np.uint8)))
    wait_for(lambda: station.outbox.sent == 1, what="the image handed to the kernel, most of it not yet sent")
    conn.send_raw(HEADER.pack(1 << 31))
    wait_for(lambda: not station.alive, what="the dock closes the link")
    conn.send_raw(b"\x00" * 32768)  # what the station still sends: unread, it would make the close a reset
    time.sleep(0.2)
    messages = []
    with pytest.raises(ConnectionClosed):
        while True:
            messages.append(conn.receive(timeout=3.0).message)
    assert [m.TYPE for m in messages] == ["camera_image", "error"], "the Error after the image, then the end"
    assert messages[-1].code == "framing"
    conn.close()


def test_a_stations_writer_is_scheduled_as_a_batch_thread_and_the_cores_loop_is_not(dock):
    """Woken by the Core's post, a writer waits for a free core instead of preempting the Core's frame (on a
    loaded machine that preemption cost the station-subscribed frame about 4 ms, tests/bench/player_frame.py)."""
    require_batch_scheduling()
    conn, _ = connect(dock)
    try:
        wait_for(lambda: os.SCHED_BATCH in policies("dock-writer"), what="the station's writer, batch scheduled")
        assert os.sched_getscheduler(threading.get_native_id()) != os.SCHED_BATCH  # this thread: the Core's
    finally:
        conn.close()


def test_a_batch_writer_runs_with_the_default_scheduling_while_an_answer_waits():
    """A peer waits for its answers: a batch writer woken on a loaded machine took ~170 ms to send each (a robot
    trial's status polls missed its counted run, tests/test_training_walk.py), so an answer makes the writer a
    default thread at once, until it is sent; monitor data alone leaves it batch."""
    require_batch_scheduling()
    box: Outbox[str] = Outbox(8, len)
    sending, gate = threading.Event(), threading.Event()
    sent: list[list[str]] = []

    def send(batch: list[str]) -> None:
        sending.set()
        assert gate.wait(10.0)
        sent.append(batch)

    writer = threading.Thread(target=box.run, args=(send, True), name="test-writer", daemon=True)
    writer.start()
    wait_for(lambda: policies("test-writer") == [os.SCHED_BATCH], what="the idle writer, batch scheduled")
    box.post("monitor")
    assert sending.wait(10.0)  # the writer is sending the post, held there
    assert policies("test-writer") == [os.SCHED_BATCH]
    box.answer("reply")
    assert policies("test-writer") == [os.SCHED_OTHER], "an answer waits: the default scheduling, at once"
    gate.set()
    wait_for(lambda: sent == [["monitor"], ["reply"]], what="the post, then the answer sent")
    wait_for(lambda: policies("test-writer") == [os.SCHED_BATCH], what="batch again once no answer waits")
    box.close()
    writer.join(2.0)
    assert not writer.is_alive()
