"""Crash containment in the Core: every stage of a frame can fail without ending the loop, and the fallbacks are safe.

A real Core drives a real SimBody (no camera: fast; with the camera where vision matters) with a real Dock
behind player.outlets.Outlets; a Collector sink keeps every message the Core publishes. Faults are injected
with Core.inject_fault (the `fault` command). What the Core hands its modules is read by recording the first
argument of their calls (the modules still run): the percepts My Environment is given, the request the motion
engine is asked for, the targets the body is written; the planner keeps the inputs it is given.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, NamedTuple

import numpy as np
import pytest
from running_core import RunningCore, collect

from player.__main__ import CoreOptions, build_core
from player.core import CAMERA_PERIOD, MOTION_GAP, STAGES, STAND_STILL, Core
from player.dock import Dock
from player.motion.manager import MotionManager
from player.outlets import Outlets
from player.planner.inputs import PlannerInputs
from protocol.framing import Connection
from protocol.messages import (
    PLAYER_STREAMS,
    ClassifiedImage,
    Command,
    CommandResult,
    CrashReport,
    Environment,
    HeadRequest,
    JointTargets,
    LinePercepts,
    MotionRequest,
    Percepts,
    PlannerState,
    Regions,
)
from protocol.posture import stand_pose
from protocol.schema import Message
from sim.body import SimBody
from sim.config import SimConfig
from tests.rigs import Collector
from tests.waiting import wait_for

WALK = MotionRequest(forward=0.15, turn=0.3, head=HeadRequest(scan=True))
LOOK = MotionRequest(head=HeadRequest(), special_action="stand")  # stand, looking straight ahead (at the ball)
VISION_MONITORS = (ClassifiedImage, Regions, Percepts, LinePercepts)


class Scripted:
    """A planner that always asks for `request`, keeping every PlannerInputs the Core gave it."""

    def __init__(self, request: MotionRequest) -> None:
        self.request = request
        self.head = request.head  # the head commands set this; the script ignores it
        self.state: PlannerState | None = None
        self.inputs: list[PlannerInputs] = []

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        self.inputs.append(inputs)
        return self.request


def first_arguments(owner: Any, method: str) -> list[Any]:
    """Replace `owner.method` by a wrapper that calls it and keeps its first argument of every call, in order."""
    calls: list[Any] = []
    wrapped = getattr(owner, method)

    def recording(first: Any, *rest: Any) -> Any:
        calls.append(first)
        return wrapped(first, *rest)

    setattr(owner, method, recording)
    return calls


class Rig(NamedTuple):
    """A Core on a SimBody with a Dock and a collecting sink, and what its modules were handed, frame by frame."""

    core: Core
    body: SimBody
    dock: Dock
    collector: Collector
    planner: Scripted
    written: list[JointTargets]  # to the body
    requests: list[MotionRequest]  # of the motion engine
    percepts: list[Percepts]  # given to My Environment


@contextmanager
def core_rig(request: MotionRequest, camera: bool = False, stand_in: bool = False) -> Iterator[Rig]:
    """A Core whose planner always asks for `request`; `stand_in`: the sensor model's percepts instead of vision's.
    Built as the player daemon builds its Core (build_core: the truth monitor hooked)."""
    body = SimBody(SimConfig(seed=2, camera=camera))
    planner = Scripted(request)
    core = build_core(body, CoreOptions(sim_percepts=stand_in), planner=planner)
    dock = Dock(name="p", team=1, number=2, streams=PLAYER_STREAMS, commands=core.commands.names, port=0)
    dock.start()
    collector = Collector()
    core.dock = Outlets(dock, [collector])
    written = first_arguments(body, "write")
    requests = first_arguments(core.motion, "step")
    percepts = first_arguments(core.me, "update")
    try:
        yield Rig(core, body, dock, collector, planner, written, requests, percepts)
    finally:
        dock.stop()
        body.close()


@pytest.fixture
def rig() -> Iterator[Rig]:
    """A walking, turning Core without camera."""
    with core_rig(WALK) as r:
        yield r


def published_in_next_step(rig: Rig) -> list[Any]:
    """Step the Core once; the messages it published in that frame."""
    before = len(rig.collector.messages)
    rig.core.step()
    return rig.collector.messages[before:]


@pytest.mark.parametrize("stage", [*STAGES, "truth"])
def test_a_fault_in_any_stage_is_reported_by_name_and_the_robot_keeps_running(rig: Rig, stage: str) -> None:
    core, collector = rig.core, rig.collector
    for _ in range(10):
        core.step()
    core.inject_fault(stage)
    core.step()
    crashes = collector.crashes()
    assert [c.module for c in crashes] == [stage] and "ModuleFault" in crashes[0].exception
    assert "Traceback" in crashes[0].traceback and crashes[0].frame == core.frame.frame
    # The frame's other stages ran, on this frame's inputs: no fallback hands on an earlier frame's percepts or ME.
    frame = core.frame
    assert len(rig.written) == 11 - (stage == "write") and len(rig.requests) == 11 - (stage == "motion")
    assert len(rig.percepts) == 11 - (stage == "environment")
    if stage != "environment":
        assert rig.percepts[-1].frame == frame.frame  # this frame's percepts (none if vision or perceive failed)
    if stage != "planner":
        given = rig.planner.inputs[-1]
        assert given.time == frame.time and (given.environment is None or given.environment.frame == frame.frame)
    for _ in range(10):
        core.step()
    assert core.crashes == 1 and core.frame.frame == 20  # the loop went on, without another fault
    assert collector.messages[-1].TYPE != CrashReport.TYPE
    assert rig.body.ground_truth().robot_height > 0.08  # still on its feet


def test_after_a_vision_fault_my_environment_is_given_no_percepts_and_no_stale_monitor_goes_out() -> None:
    with core_rig(LOOK, camera=True) as rig:
        for _ in range(10):
            rig.core.step()
        assert rig.percepts[-1].objects, "vision sees the ball ahead (and landmarks) before the fault"
        rig.core.inject_fault("vision")
        published = published_in_next_step(rig)
        frame = rig.core.frame
        assert rig.percepts[-1] == Percepts(frame.time, frame.frame)  # nothing seen: not the last frame's percepts
        assert [m.module for m in published if isinstance(m, CrashReport)] == ["vision"]
        assert not [m for m in published if isinstance(m, VISION_MONITORS)]  # the monitors keep the last frame shown
        published = published_in_next_step(rig)
        assert rig.percepts[-1].objects and rig.percepts[-1].frame == rig.core.frame.frame  # vision is back
        assert {type(m) for m in published} >= set(VISION_MONITORS)


def test_after_a_fault_in_my_environment_the_planner_is_given_no_ball() -> None:
    with core_rig(LOOK, stand_in=True) as rig:
        for _ in range(10):
            rig.core.step()

        def ball_given() -> bool:
            environment = rig.planner.inputs[-1].environment
            return environment is not None and any(o.kind == "ball" for o in environment.objects)

        assert ball_given(), "My Environment has the ball ahead before the fault"
        rig.core.inject_fault("environment")
        published = published_in_next_step(rig)
        assert rig.planner.inputs[-1].environment is None  # not the last frame's ball: it would chase a phantom
        assert not [m for m in published if isinstance(m, Environment)]
        rig.core.step()
        assert ball_given()  # ME is back (its windows kept the earlier records)


def test_a_failing_planner_stands_still_with_the_head_still(rig: Rig) -> None:
    core = rig.core
    for _ in range(10):
        core.step()
    assert rig.requests[-1] == WALK
    core.inject_fault("planner")
    core.step()
    assert rig.requests[-1] == STAND_STILL  # not the last request: that would keep the robot walking
    assert rig.requests[-1].special_action == "stand" and rig.requests[-1].head == HeadRequest()
    assert not rig.requests[-1].head.scan and (WALK.forward, WALK.turn) != (0.0, 0.0)
    core.step()
    assert rig.requests[-1] == WALK  # the planner is back


def test_a_failing_motion_engine_holds_the_standing_posture(rig: Rig) -> None:
    core, body = rig.core, rig.body
    for _ in range(10):
        core.step()
    walking = rig.written[-1].positions
    assert not np.allclose(walking[-1], stand_pose(), atol=0.02)  # mid-stride
    core.inject_fault("motion")
    core.step()
    held = rig.written[-1].positions
    assert held.shape == (1, len(stand_pose())) and np.array_equal(held[0], stand_pose())  # not a replay
    core.step()
    resumed = rig.written[-1].positions  # the engine again, from the measured joints
    assert len(resumed) <= 5 and not np.array_equal(resumed[0], stand_pose())
    assert np.abs(resumed[0] - core.frame.joints).max() < 0.2
    for _ in range(30):
        core.step()
    assert body.pending <= 5  # no backlog of motion frames after the fault
    assert body.ground_truth().robot_height > 0.08


def test_frames_the_body_ran_on_without_the_core_restart_the_motion_engine_rather_than_flood_it(rig: Rig) -> None:
    """A shared world not waiting for a slow player (one starting under load) runs on without it; the player's next
    answer must be a frame's targets, not seconds of them (in a match, 42 s of them exceeded the body link's frame
    size, the answer was never sent and the robot stood for the rest of the match)."""
    core, body = rig.core, rig.body
    for _ in range(5):
        core.step()
    for _ in range(60):  # 2 s of camera frames the body runs without the Core
        body.read()
    core.step()
    assert len(rig.written[-1].positions) <= 5  # one camera frame's worth (4 or 5 motion frames of 8 ms)
    assert core.crashes == 0
    for _ in range(10):
        core.step()
    assert body.pending <= 5 and body.ground_truth().robot_height > 0.08


def test_a_stall_shorter_than_the_motion_gap_leaves_no_motion_delay(rig: Rig) -> None:
    """After a stall below MOTION_GAP the engine's clock moves on to the frame: no targets for time already past
    queue behind the body's (after one of 0.47 s, 62 rows were still queued 90 frames later, against 5)."""
    core, body = rig.core, rig.body
    for _ in range(5):
        core.step()
    stall = 14  # camera frames (0.47 s) the body runs without the Core
    assert stall * CAMERA_PERIOD < MOTION_GAP, "below the gap that restarts the engine from the joints"
    for _ in range(stall):
        body.read()
    core.step()
    assert len(rig.written[-1].positions) <= 5  # one camera frame's worth, not the stall's
    for _ in range(90):
        core.step()
    assert body.pending <= 5
    assert core.crashes == 0 and body.ground_truth().robot_height > 0.08


@pytest.mark.parametrize("joints", [False, True], ids=["clock only", "from the joints"])
def test_a_special_action_under_way_keeps_its_keyframe_timing_across_a_sync(joints: bool) -> None:
    """The Core moves the engine's clock on after a stall (from the measured joints after a long one): the action
    (and the head scan) go on where they were, not skipped forward by the gap (a jump of 0.08-0.10 rad in a frame)."""
    kick = MotionRequest(head=HeadRequest(scan=True), special_action="kick_forward")
    steady, stalled = MotionManager(), MotionManager()
    for manager in (steady, stalled):
        manager.sync(0.0, stand_pose())
        manager.step(kick, 0.3)  # s into the kick
    gap = 0.1  # s
    if joints:
        stalled.sync(stalled.time + gap, stalled.current.copy())
    else:
        stalled.sync(stalled.time + gap)
    assert stalled.playing is not None and stalled.playing.action.name == "kick_forward"
    after = steady.step(kick, 0.5).positions
    assert np.abs(stalled.step(kick, 0.5 + gap).positions - after).max() < 1e-6
    assert np.abs(after[0] - after[-1]).max() > 0.01, "the kick moves meanwhile (so the test can fail)"


def test_a_reply_that_raises_is_reported_and_the_frames_other_commands_are_answered(rig: Rig) -> None:
    def cyclic() -> tuple[str, object]:
        value: list[object] = []
        value.append(value)  # a handler's bug: a value that contains itself, which no encoder can send
        return "cyclic", value

    rig.core.commands.add("cyclic", cyclic)
    conn = Connection.connect("127.0.0.1", rig.dock.port)
    try:
        conn.client_handshake("station", "pytest")
        for number, name in enumerate(("ping", "cyclic", "ping"), 1):
            conn.send(Command(number, name))
        # All three wait in the dock's inbox, so that the next frame answers them as one batch.
        wait_for(lambda: len(rig.dock._server.inbox) == 3, what="the three commands in the dock's inbox")
        rig.core.step()
        got = {m.id: m for m in collect(conn, 1.0) if isinstance(m, CommandResult)}
    finally:
        conn.close()
    assert got[1].ok and got[3].ok and got[1].text == got[3].text == "pong"  # the one after the failure too
    assert not got[2].ok and "cyclic" in got[2].text and "RecursionError" in got[2].text  # its sender is told
    crashes = rig.collector.crashes()
    assert [c.module for c in crashes] == ["commands"] and "RecursionError" in crashes[0].exception
    assert rig.core.crashes == 1


def test_a_handler_that_raises_gives_a_failed_result_and_the_loop_goes_on() -> None:
    def broken() -> tuple[str, object]:
        return "never", 1 / 0

    with RunningCore(camera=False, setup=lambda core, body: core.commands.add("broken", broken)) as rc:
        conn = rc.station({})
        conn.send(Command(1, "broken"))
        conn.send(Command(2, "ping"))
        got = {m.id: m for m in collect(conn, 2.0) if isinstance(m, CommandResult)}
        conn.close()
        assert not got[1].ok and "ZeroDivisionError" in got[1].text and "broken" in got[1].text
        assert got[2].ok and got[2].text == "pong"
        assert rc.thread.is_alive() and rc.core.crashes == 0


def test_a_sink_that_raises_loses_nothing_for_the_others_and_is_counted() -> None:
    """A frame's messages go to every sink in order (publish_all); a sink's failure is counted, never raised."""

    class Broken(Collector):
        def publish(self, msg: Message) -> None:
            raise RuntimeError("disk full")

    dock = Dock(name="p", team=1, number=2, streams=PLAYER_STREAMS, commands=(), port=0)  # no station: wants none
    first, broken, last = Collector(), Broken(), Collector()
    outlets = Outlets(dock, [first, broken, last])
    messages = [Percepts(float(i), i) for i in range(3)]
    assert outlets.wanted((Percepts.TYPE, Regions.TYPE)) == {Percepts.TYPE, Regions.TYPE}  # the sinks want all
    outlets.publish_all(messages)
    assert first.messages == last.messages == messages
    assert outlets.sink_errors == 3
