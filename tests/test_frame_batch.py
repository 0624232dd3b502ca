"""A frame's messages go out together (player/outlets.py FrameBatch, the Core's publish stage and hooks).

A real Core on a real SimBody (no camera) publishes through Outlets to a real Dock on 127.0.0.1 with a
station subscribed to every stream, and to a Collector sink. CountingOutlets is Outlets itself, counting the
calls it is given; the messages still go to the dock and the station.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import NamedTuple

import pytest

from player.__main__ import build_core
from player.core import Core
from player.dock import Dock
from player.log_forwarder import text_log_handler
from player.outlets import Outlets, Sink
from protocol.framing import Connection
from protocol.messages import PLAYER_STREAMS, CrashReport, GroundTruth, PlayerStatus, SensorFrame, Subscribe, TextLog
from protocol.schema import Message
from sim.body import SimBody
from sim.config import SimConfig
from tests.rigs import Collector
from tests.running_core import collect
from tests.waiting import wait_for

MARK = "hook's mark"  # the text of the TextLog the test's hook publishes
STATION_RATE = 1000.0  # Hz a stream: every frame's message
STATUS_WAIT = 3.0  # s of wall time to wait for a frame with a PlayerStatus (one a second)


class CountingOutlets(Outlets):
    """Outlets, keeping what each frame asked (`asked`: streams, per `wanted` or `wants` call) and handed over."""

    def __init__(self, dock: Dock, sinks: Sequence[Sink]) -> None:
        super().__init__(dock, sinks)
        self.asked: list[tuple[str, ...]] = []
        self.handed: list[list[Message]] = []  # per publish_all call
        self.single: list[Message] = []  # per publish call

    def wanted(self, streams: Iterable[str]) -> frozenset[str]:
        streams = tuple(streams)
        self.asked.append(streams)
        return super().wanted(streams)

    def wants(self, stream: str) -> bool:
        self.asked.append((stream,))
        return super().wants(stream)

    def publish_all(self, messages: Sequence[Message]) -> None:
        self.handed.append(list(messages))
        super().publish_all(messages)

    def publish(self, msg: Message) -> None:
        self.single.append(msg)
        super().publish(msg)

    def clear(self) -> None:
        self.asked.clear()
        self.handed.clear()
        self.single.clear()


class Rig(NamedTuple):
    """A Core publishing to a real dock, with a station subscribed to every stream."""

    core: Core
    outlets: CountingOutlets
    station: Connection
    collector: Collector


def mark(frame: SensorFrame, outlet: Sink) -> None:
    """A hook that publishes one TextLog a frame."""
    if outlet.wants(TextLog.TYPE):
        outlet.publish(TextLog(frame.time, "INFO", "test", MARK))


@contextmanager
def rig() -> Iterator[Rig]:
    """The Core (as the player daemon builds it, the truth monitor hooked; then the `mark` hook), its log lines
    forwarded through the Core as the daemon does, and a station subscribed to every stream."""
    body = SimBody(SimConfig(seed=2, camera=False))
    core = build_core(body)
    core.add_hook("mark", mark)
    dock = Dock(name="p", team=1, number=2, streams=PLAYER_STREAMS, commands=core.commands.names, port=0)
    dock.start()
    collector = Collector()
    outlets = CountingOutlets(dock, [collector])
    core.dock = outlets
    handler = text_log_handler(core, lambda: core.frame.time if core.frame else 0.0)
    logging.getLogger("player").addHandler(handler)
    station = Connection.connect("127.0.0.1", dock.port)
    try:
        station.client_handshake("station", "pytest")
        station.send(Subscribe(dict.fromkeys(PLAYER_STREAMS, STATION_RATE)))
        wait_for(lambda: dock.wants(GroundTruth.TYPE), what="the station's subscription")
        core.step()
        outlets.clear()
        yield Rig(core, outlets, station, collector)
    finally:
        logging.getLogger("player").removeHandler(handler)
        station.close()
        dock.stop()
        body.close()


@pytest.fixture(scope="module")
def frame_with_status() -> Iterator[tuple[Rig, list[Message], list[Message]]]:
    """Frames stepped until one published a PlayerStatus: that frame's publish_all messages, and what the
    station received of it."""
    with rig() as r:
        end = time.monotonic() + STATUS_WAIT
        while time.monotonic() < end:
            r.outlets.clear()
            r.core.step()
            assert len(r.outlets.handed) == 1, "one publish_all a frame"
            if any(isinstance(m, PlayerStatus) for m in r.outlets.handed[0]):
                break
        else:
            pytest.fail(f"no PlayerStatus within {STATUS_WAIT} s")
        frame = r.core.frame.frame
        received = [m for m in collect(r.station, 1.0) if getattr(m, "frame", frame) == frame]
        yield r, r.outlets.handed[0], received


def test_a_frames_messages_are_the_monitors_then_the_status_then_the_hooks(frame_with_status):
    r, handed, _ = frame_with_status
    types = [m.TYPE for m in handed]
    status = types.index(PlayerStatus.TYPE)
    hooks = [i for i, m in enumerate(handed) if m.TYPE == GroundTruth.TYPE or isinstance(m, TextLog)]
    assert status > 0, f"the monitors first: {types}"
    assert hooks and min(hooks) > status, f"the hooks' messages last: {types}"
    assert [handed[i].TYPE for i in hooks] == [GroundTruth.TYPE, TextLog.TYPE], "the hooks in the order added"
    assert r.outlets.single == [], "nothing published one by one"


def test_each_stream_is_asked_about_once_a_frame(frame_with_status):
    r, _, _ = frame_with_status
    asked = [s for call in r.outlets.asked for s in call]
    assert len(r.outlets.asked) == 1, f"one look a frame: {r.outlets.asked}"
    assert len(asked) == len(set(asked)) and {GroundTruth.TYPE, TextLog.TYPE} <= set(asked)


def test_the_station_receives_the_frames_messages(frame_with_status):
    _, handed, received = frame_with_status
    types = {m.TYPE for m in received}
    assert {PlayerStatus.TYPE, GroundTruth.TYPE} <= types, f"got {sorted(types)}"
    assert any(isinstance(m, TextLog) and m.text == MARK for m in received)


def test_what_a_hook_published_before_it_raised_goes_out_then_its_crash() -> None:
    """The crash report and its log line go in the frame's batch, after what the frame published before."""

    def faulty(frame: SensorFrame, outlet: Sink) -> None:
        outlet.publish(TextLog(frame.time, "INFO", "test", "before the fault"))
        raise RuntimeError("a hook's bug")

    with rig() as r:
        r.core.add_hook("faulty", faulty)
        r.core.step()
        assert r.outlets.single == [] and len(r.outlets.handed) == 1, "the crash went in the frame's batch"
        sent = [m.TYPE if not isinstance(m, TextLog) else m.text for m in r.outlets.handed[0]]
        received = collect(r.station, 1.0)
    crash = sent.index(CrashReport.TYPE)
    assert sent.index(MARK) < sent.index("before the fault") < crash, f"in the frame's order: {sent}"
    assert any("faulty raised" in str(s) for s in sent[:crash]), f"its log line before the report: {sent}"
    got = [m.TYPE if not isinstance(m, TextLog) else m.text for m in received]
    assert "before the fault" in got and CrashReport.TYPE in got
    assert got.index(GroundTruth.TYPE) < got.index("before the fault") < got.index(CrashReport.TYPE), got


def test_a_fault_in_the_publish_stage_is_reported_after_the_frames_monitors() -> None:
    with rig() as r:
        r.core.inject_fault("publish")
        r.core.step()
        assert r.outlets.single == [] and len(r.outlets.handed) == 1
        received = [m.TYPE for m in collect(r.station, 1.0)]
    assert CrashReport.TYPE in received and received.index(GroundTruth.TYPE) < received.index(CrashReport.TYPE)


def test_a_fault_in_send_is_reported_at_once() -> None:
    with rig() as r:
        r.core.inject_fault("send")
        r.core.step()
        single = r.outlets.single
        assert [m.TYPE for m in single] == [TextLog.TYPE, CrashReport.TYPE], "its log line, then its report"
        assert r.outlets.handed == [[m] for m in single], "nothing else: the frame's batch was not sent"
        assert CrashReport.TYPE in [m.TYPE for m in collect(r.station, 1.0)]
