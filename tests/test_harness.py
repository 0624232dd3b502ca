"""sim.harness on a real SimBody: which frames a run answers, judges and keeps, and how it stops."""

from __future__ import annotations

import numpy as np
import pytest

from protocol.messages import JointTargets, SensorFrame
from protocol.posture import stand_pose
from sim.body import SimBody
from sim.config import SimConfig
from sim.harness import Harness


class Holder:
    """Holds the standing posture, one motion frame per camera frame, and notes what it was given."""

    def __init__(self) -> None:
        self.started: list[float] = []  # s, frame times it was started on
        self.answered: list[float] = []  # s, frame times it answered

    def start(self, frame: SensorFrame) -> None:
        self.started.append(frame.time)

    def step(self, frame: SensorFrame) -> JointTargets:
        self.answered.append(frame.time)
        return JointTargets(stand_pose()[np.newaxis, :].astype(np.float32), frame.time)


@pytest.fixture
def harness():
    with Harness(SimBody(SimConfig(seed=1, camera=False)), Holder()) as h:
        yield h


def test_a_timed_run_answers_the_frames_before_its_end_and_keeps_the_one_at_it(harness: Harness) -> None:
    holder = harness.controller
    assert isinstance(holder, Holder)
    run = harness.run(1.0)
    assert run.frames == 30 and holder.answered[0] == 0.0 and holder.answered[-1] < 1.0
    assert harness.frame is not None and harness.frame.time == pytest.approx(1.0)  # read, the truth's time
    assert run.end == pytest.approx(1.0) and harness.truth().time == pytest.approx(1.0)
    assert not run.fell and run.stopped is None
    harness.run(0.5)
    assert holder.answered[30] == pytest.approx(1.0), "the next run answers the kept frame first"
    assert holder.started == [0.0], "started once, on the first frame"


def test_a_run_stops_on_its_condition_after_answering_that_frame(harness: Harness) -> None:
    holder = harness.controller
    assert isinstance(holder, Holder)
    run = harness.run(5.0, until=lambda truth: truth.time >= 0.5)
    assert run.stopped == pytest.approx(0.5) and holder.answered[-1] == pytest.approx(0.5)
    assert harness.run(frames=3).frames == 3 and len(holder.answered) == run.frames + 3
    with pytest.raises(ValueError, match="never end"):
        harness.run()


def test_settle_reads_without_writing_and_a_placement_restarts_the_controller(harness: Harness) -> None:
    holder = harness.controller
    assert isinstance(holder, Holder)
    harness.run(0.2)
    harness.place(0.5, 0.5, 1.0)
    frame = harness.settle(0.3)
    assert frame.time == pytest.approx(0.2 + 0.3, abs=0.02) and holder.answered[-1] < 0.2
    assert harness.body.pending == 0, "nothing written while it settled"
    harness.run(frames=1)
    assert holder.started == [0.0, frame.time] and holder.answered[-1] == frame.time
    robot = harness.truth().robot
    assert abs(robot.x - 0.5) < 0.02 and abs(robot.theta - 1.0) < 0.05


def test_with_answer_last_a_timed_run_answers_the_frame_at_its_end_and_the_next_reads_afresh() -> None:
    with Harness(SimBody(SimConfig(seed=1, camera=False)), Holder(), answer_last=True) as harness:
        holder = harness.controller
        assert isinstance(holder, Holder)
        run = harness.run(1.0)
        assert run.frames == 31 and holder.answered[-1] == pytest.approx(1.0), "the frame at the end is answered"
        harness.body.place_ball(0.5, 0.5)  # changed between runs: the next run's first frame must see it
        harness.run(0.5)
        assert holder.answered[31] > 1.0, "the next run answers a frame read after the change"
        assert len(set(holder.answered)) == len(holder.answered), "no frame answered twice"


def test_a_core_under_the_harness_keeps_its_write_stage_contained() -> None:
    """A body that refuses the Core's targets (not finite) is a crash report, as on the player, not the run's end."""
    from station.player_controllers import CoreController

    body = SimBody(SimConfig(seed=1, camera=False))
    player = CoreController(body)
    motion = player.core.motion
    good_step = motion.step

    def not_finite(*args: object, **kwargs: object) -> JointTargets:
        targets = good_step(*args, **kwargs)
        return JointTargets(np.full_like(targets.positions, np.nan), targets.time)

    with Harness(body, player, answer_last=True) as harness:
        harness.run(0.3)
        motion.step = not_finite  # type: ignore[method-assign]
        run = harness.run(0.3)
        motion.step = good_step  # type: ignore[method-assign]
        harness.run(0.3)
    assert run.frames >= 9 and player.core.status().crashes >= 1
