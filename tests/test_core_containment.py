"""Crash containment in the Core: every stage of a frame can fail without ending the loop, and the fallbacks are safe.

A real Core drives a real SimBody (no camera: fast) with a real Dock behind player.outlets.Outlets; a sink
keeps every message the Core publishes. Faults are injected with Core.inject_fault (the `fault` command).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from running_core import RunningCore, collect

from player.__main__ import truth_monitor
from player.core import STAGES, STAND_STILL, Core
from player.dock import Dock
from player.outlets import Outlets
from player.planner.inputs import PlannerInputs
from protocol.messages import (
    PLAYER_STREAMS,
    Command,
    CommandResult,
    CrashReport,
    HeadRequest,
    JointTargets,
    MotionRequest,
)
from protocol.posture import stand_pose
from protocol.schema import Message
from sim.body import SimBody
from sim.config import SimConfig

WALK = MotionRequest(forward=0.15, turn=0.3, head=HeadRequest(scan=True))


class Walker:
    """A planner that always walks forward while turning, scanning with the head."""

    head = HeadRequest(scan=True)

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        return WALK


class Collector:
    """A sink keeping every message."""

    def __init__(self) -> None:
        self.messages: list[Message] = []

    def wants(self, stream: str) -> bool:
        return True

    def publish(self, msg: Message) -> None:
        self.messages.append(msg)

    def crashes(self) -> list[CrashReport]:
        return [m for m in self.messages if isinstance(m, CrashReport)]


class WrittenBody(SimBody):
    """A SimBody that keeps every JointTargets written to it (what the body receives)."""

    def __init__(self, config: SimConfig) -> None:
        super().__init__(config)
        self.written: list[JointTargets] = []

    def write(self, targets: JointTargets) -> None:
        self.written.append(targets)
        super().write(targets)


@pytest.fixture
def rig() -> Iterator[tuple[Core, WrittenBody, Collector]]:
    """A walking Core on a SimBody, a Dock and a collecting sink; the truth monitor hooked as in the player."""
    body = WrittenBody(SimConfig(seed=2, camera=False))
    core = Core(body, planner=Walker())
    core.add_hook("truth", truth_monitor(body))
    dock = Dock(name="p", team=1, number=2, streams=PLAYER_STREAMS, commands=core.commands.names, port=0)
    dock.start()
    collector = Collector()
    core.dock = Outlets(dock, [collector])
    requests: list[MotionRequest] = []
    motion_step = core.motion.step

    def recording_step(request: MotionRequest, until: float) -> JointTargets:  # what the motion engine is asked
        requests.append(request)
        return motion_step(request, until)

    core.motion.step = recording_step  # type: ignore[method-assign]
    core.requests = requests  # type: ignore[attr-defined]
    try:
        yield core, body, collector
    finally:
        dock.stop()
        body.close()


@pytest.mark.parametrize("stage", [*STAGES, "truth"])
def test_a_fault_in_any_stage_is_reported_by_name_and_the_robot_keeps_running(rig, stage: str) -> None:
    core, body, collector = rig
    for _ in range(10):
        core.step()
    core.inject_fault(stage)
    core.step()
    crashes = collector.crashes()
    assert [c.module for c in crashes] == [stage] and "ModuleFault" in crashes[0].exception
    assert "Traceback" in crashes[0].traceback and crashes[0].frame == core.frame.frame
    for _ in range(10):
        core.step()
    assert core.crashes == 1 and core.frame.frame == 20  # the loop went on, without another fault
    assert collector.messages[-1].TYPE != CrashReport.TYPE
    assert body.ground_truth().robot_height > 0.08  # still on its feet


def test_a_failing_planner_stands_still_with_the_head_still(rig) -> None:
    core, _, collector = rig
    for _ in range(10):
        core.step()
    assert core.requests[-1] == WALK
    core.inject_fault("planner")
    core.step()
    assert core.requests[-1] == STAND_STILL  # not the last request: that would keep the robot walking
    assert core.requests[-1].special_action == "stand" and core.requests[-1].head == HeadRequest()
    assert not core.requests[-1].head.scan and (WALK.forward, WALK.turn) != (0.0, 0.0)
    core.step()
    assert core.requests[-1] == WALK  # the planner is back


def test_a_failing_motion_engine_holds_the_standing_posture(rig) -> None:
    core, body, _ = rig
    for _ in range(10):
        core.step()
    walking = body.written[-1].positions
    assert not np.allclose(walking[-1], stand_pose(), atol=0.02)  # mid-stride
    core.inject_fault("motion")
    core.step()
    held = body.written[-1].positions
    assert held.shape == (1, len(stand_pose())) and np.array_equal(held[0], stand_pose())  # not a replay
    core.step()
    resumed = body.written[-1].positions  # the engine again, from the measured joints
    assert len(resumed) <= 5 and not np.array_equal(resumed[0], stand_pose())
    assert np.abs(resumed[0] - core.frame.joints).max() < 0.2
    for _ in range(30):
        core.step()
    assert body.pending <= 5  # no backlog of motion frames after the fault
    assert body.ground_truth().robot_height > 0.08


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
