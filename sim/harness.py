"""One simulated robot and what drives it, in lockstep: the loop every trial, test and bench of a body runs.

Per camera frame the harness reads the SimBody, hands the frame to its Controller (whatever turns a
SensorFrame into JointTargets: the player's motion engine, its whole Core, a training candidate), writes
the targets back, and judges the frame on the simulator's truth: whether the robot is down (sim.falls),
whether a trial's stop condition holds, and what a trial records (`on_frame`). The truth is read after the
targets are written, so a controller's own state (a planner's action, say) belongs to the same frame as
the truth it is judged with; writing moves nothing, so it is the truth the frame was read at.

The frame a timed run reads at or past its end is, by default, kept for the next run to answer first (a walk
run: the next request answers it, as the walk trials always did); for that frame a stop condition sees the
new truth beside the controller's state of the frame before. With `answer_last` the run answers and judges
it itself (a Core's trials, as the Core's own loop does), so that what is changed between runs (a ball put
somewhere else) is in the first frame the next run answers.

The harness knows nothing of the player (sim imports protocol only): station.player_controllers wraps the
MotionManager and the Core as Controllers. The same seed gives the same run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType
from typing import Protocol, TypeVar

from protocol.messages import GroundTruth, JointTargets, SensorFrame
from sim.body import SimBody
from sim.falls import fallen

#: s: frame times are whole physics steps, a run's end a sum of floats; this much short of it counts as there.
TIME_EPSILON = 1e-9

_Owner = TypeVar("_Owner", bound="BodyOwner")
#: A trial's stop condition on the truth of a frame (it may read the controller too): True ends the run.
Until = Callable[[GroundTruth], bool]
#: What a trial records per frame: called with the frame read and the truth after it was answered.
FrameHook = Callable[[SensorFrame, GroundTruth], None]


class Controller(Protocol):
    """What drives the body: started on the first frame it gets (after a placement, again), then stepped."""

    def start(self, frame: SensorFrame) -> None:
        """The first frame it answers (the robot stands where it was put); given before `step` on it."""
        ...

    def step(self, frame: SensorFrame) -> JointTargets | None:
        """Joint targets up to the next camera frame (None: nothing to write this frame)."""
        ...


@dataclass(frozen=True)
class Run:
    """What one `Harness.run` did: frames answered, the simulated time at its end (s), whether the robot was
    down in any of them, and when the stop condition held (s; None: the run took all its time)."""

    frames: int
    end: float
    fell: bool
    stopped: float | None


class BodyOwner:
    """What owns one SimBody (the harness, and the trials built on one): the simulated time, the truth, and a
    context manager that closes the body."""

    body: SimBody

    @property
    def time(self) -> float:
        """s, simulated time now."""
        return self.body.time

    def truth(self) -> GroundTruth:
        """The simulator's truth now (for judging only)."""
        return self.body.ground_truth()

    def close(self) -> None:
        """Release the simulator."""
        self.body.close()

    def __enter__(self: _Owner) -> _Owner:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class Harness(BodyOwner):
    """A SimBody driven by a Controller, one camera frame at a time; a context manager that closes the body."""

    def __init__(
        self, body: SimBody, controller: Controller, on_frame: FrameHook | None = None, answer_last: bool = False
    ) -> None:
        """`on_frame`: what a trial records per frame; `answer_last`: a timed run answers the frame at its end
        itself instead of keeping it for the next run (see the module docstring)."""
        self.body = body
        self.controller = controller
        self.on_frame = on_frame
        self.answer_last = answer_last
        #: The last frame read (None before the first).
        self.frame: SensorFrame | None = None
        self._pending: SensorFrame | None = None  # the frame in hand: read (settled, or past a run's end), unanswered
        self._fresh = True  # the controller starts on the next frame it settles on or answers

    def restart(self) -> None:
        """Start the controller afresh on the next frame (after the robot was moved)."""
        self._pending = None
        self._fresh = True

    def place(self, x: float, y: float, theta: float, roll: float = 0.0) -> None:
        """Teleport the robot (sim.body.SimBody.place_robot: standing, or lying with `roll`) and restart."""
        self.body.place_robot(x, y, theta, roll)
        self.restart()

    def settle(self, seconds: float) -> SensorFrame:
        """Let the robot stand as it is, nothing written, for `seconds` s; the frame it ends on (returned) is the
        one the next run answers first, and a restarted controller is started on it now."""
        since = self.body.time
        frame = self.body.read()
        while frame.time - since < seconds - TIME_EPSILON:
            frame = self.body.read()
        self.frame = self._pending = frame
        self._start_if_fresh(frame)
        return frame

    def run(
        self,
        seconds: float | None = None,
        *,
        frames: int | None = None,
        until: Until | None = None,
        stop_on_fall: bool = False,
    ) -> Run:
        """Drive the body for `seconds` s of simulated time, at most `frames` frames, until `until(truth)` holds,
        or, with `stop_on_fall`, until the robot is down; whichever comes first.

        A run of `seconds` answers the frames before its end: it reads the first frame at or past it (the truth
        there is the state the run leaves), judges it, and keeps it for the next run, which answers it first
        without judging it again (with `answer_last`, it answers that frame too). Every other frame is judged
        right after it is answered; the frames `settle` read are not judged. A stop by `frames`, `until` or a
        fall comes after the frame is answered."""
        if seconds is None and frames is None and until is None:
            raise ValueError("Harness.run: give seconds, frames or until, or it would never end")
        end = None if seconds is None else self.body.time + seconds
        count, fell = 0, False
        while frames is None or count < frames:
            in_hand = self._pending is not None  # read before this run: judged then, or settled
            frame = self._take_frame()
            at_end = end is not None and frame.time >= end - TIME_EPSILON
            if at_end and not self.answer_last:
                self._pending = frame  # the next run answers it first, without judging it again
                truth = self.body.ground_truth()
            else:
                truth = self._answer(frame)
                count += 1
            if not in_hand:
                down = fallen(truth)
                fell = fell or down
                if until is not None and until(truth):
                    return Run(count, self.body.time, fell, self.body.time)
                if down and stop_on_fall:
                    break
            if at_end:
                break
        return Run(count, self.body.time, fell, None)

    def _take_frame(self) -> SensorFrame:
        """The frame in hand (read by `settle` or at the end of the last run), else the next one read."""
        frame, self._pending = self._pending, None
        if frame is None:
            frame = self.frame = self.body.read()
        return frame

    def _answer(self, frame: SensorFrame) -> GroundTruth:
        """The controller's targets for `frame`, written; the truth after it, recorded."""
        self._start_if_fresh(frame)
        targets = self.controller.step(frame)
        if targets is not None:
            self.body.write(targets)
        truth = self.body.ground_truth()
        if self.on_frame is not None:
            self.on_frame(frame, truth)
        return truth

    def _start_if_fresh(self, frame: SensorFrame) -> None:
        if self._fresh:
            self._fresh = False
            self.controller.start(frame)
