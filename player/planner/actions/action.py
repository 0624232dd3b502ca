"""The Action layer (report Sec. 5.1.3, Fig. 5.3): a series of operations with memory and a time limit.

Each frame an action either continues, giving the motion request for this frame, or halts, giving
the cause; the role decides from the cause what comes next. An action remembers what it has done
(when it started, what it saw) until it is reset; the factory resets it every time a role picks it,
so a reused action behaves as if it were new.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import ClassVar

from player.planner.basic_skills import BasicSkills
from player.planner.params import PlannerParams
from player.planner.world_model import WorldModel
from protocol.messages import MotionRequest


class Cause(Enum):
    """Why an action halted (Fig. 5.3): the basis of the role's next decision."""

    SUCCESS = "success"  # it did what it is for
    TIMEOUT = "timeout"  # its time limit passed first
    BALL_LOST = "ball lost"  # the ball it works on is no longer seen
    HOLD_LIMIT = "hold limit"  # the ball-holding time limit passed: the ball was released
    FAILED = "failed"  # it cannot go on (e.g. the ball slipped away from the chest)
    BALL_NEAR = "ball near"  # a positioning action: the ball came into the zone where the role plays it
    INTERRUPTED = "interrupted"  # the role stopped it (its own condition, e.g. the ball left the goalie's zone)


#: One frame of an action: the request to send (it continues), or why it halted.
Step = MotionRequest | Cause


class Action:
    """Base of every action: a name, a time limit, memory from `reset` on, and `step` each frame."""

    name: ClassVar[str] = ""

    def __init__(self, params: PlannerParams) -> None:
        self.params = params
        self.started: float | None = None  # s, time of the first step since the reset
        self.reset()

    @property
    def time_limit(self) -> float:
        """s an action may run before it halts with TIMEOUT (inf: no limit)."""
        return float("inf")

    def reset(self) -> None:
        """Forget everything: the next step is the first (subclasses clear their own memory too)."""
        self.started = None

    def elapsed(self, now: float) -> float:
        """s from the first step after the reset to `now` (s)."""
        return 0.0 if self.started is None else now - self.started

    def step(self, world: WorldModel, skills: BasicSkills) -> Step:
        """The next operation: a MotionRequest to continue, or the Cause of the halt."""
        if self.started is None:
            self.started = world.time
        if self.elapsed(world.time) > self.time_limit:
            return Cause.TIMEOUT
        return self.operate(world, skills)

    def operate(self, world: WorldModel, skills: BasicSkills) -> Step:
        """This frame's operation (the time limit is already checked)."""
        raise NotImplementedError


#: Where the referee takes a held ball to sit: its centre within HOLD_RADIUS of the chin point, CHIN_X ahead of the
#: body centre (station/match/referee.py), widened by HOLD_MARGIN for the error of our estimate. m, robot frame.
CHIN_X = 0.14
HOLD_RADIUS = 0.05
HOLD_MARGIN = 0.03


def at_chin(x: float, y: float, margin: float = HOLD_MARGIN) -> bool:
    """Whether a ball estimated at robot-frame (x, y) m lies where the referee calls it held (`margin` m wider)."""
    return math.hypot(x - CHIN_X, y) <= HOLD_RADIUS + margin


@dataclass
class Hold:
    """One hold of the ball at the chin: since when, and how far it has carried the ball (m, summed from the pose
    estimate frame by frame; a jump of the estimate larger than MAX_STEP in a frame is localization's, not a walk's,
    and does not count)."""

    since: float  # s
    carried: float = 0.0  # m
    last: tuple[float, float] | None = None  # m, our field position at the last frame counted

    def update(self, world: WorldModel) -> None:
        """Count the walk since the last frame."""
        pose = world.pose
        if pose is None:
            return
        here = (pose.x, pose.y)
        if self.last is not None:
            step = math.dist(here, self.last)
            self.carried += step if step <= MAX_STEP else 0.0
        self.last = here


MAX_STEP = 0.05  # m in one camera frame: more than 4 times the walk's fastest (0.3 m/s over 1/30 s)


def watch_chin(world: WorldModel, hold: Hold | None, margin: float = HOLD_MARGIN) -> Hold | None:
    """`hold` after this frame, judged by where the ball is seen now, as the referee does: at the chin (`at_chin`,
    `margin` m wider) a hold begins (unless one runs), seen away from it the hold is over. An unseen ball changes
    nothing."""
    ball = world.ball
    if ball is None or not ball.fresh:
        return hold
    if not at_chin(ball.x, ball.y, margin):
        return None
    return hold if hold is not None else Hold(world.time)


class HoldAware(Action):
    """An action that may have the ball at the chin (grab, align, dribble, the kick's set-up): it shares the Hold
    under way (`hold`: the role passes it on from action to action, one hold running on) and tells when it has
    lasted or carried the ball too long."""

    ends_hold = False  # True: once it halts, the ball is no longer held (a kick)

    def reset(self) -> None:
        super().reset()
        self.held: Hold | None = None

    def hold(self, held: Hold | None) -> None:
        """The hold under way (None: none)."""
        self.held = held

    def begin_hold(self, world: WorldModel) -> None:
        """The hold begins now, unless it already has."""
        if self.held is None:
            self.held = Hold(world.time)

    def follow_chin(self, world: WorldModel) -> None:
        """Judge the hold by where the ball is seen now, as the referee does (`watch_chin`)."""
        self.held = watch_chin(world, self.held)

    def let_go_overdue(self, world: WorldModel) -> bool:
        """Whether the hold has outlasted holding_limit by release_time (a let-go's own time) with the ball not yet
        seen off the chin: the last moment to give up, before the referee's call."""
        held = self.held
        return held is not None and world.time - held.since > self.params.holding_limit + self.params.release_time

    def held_too_long(self, world: WorldModel) -> bool:
        """Whether the hold has lasted holding_limit s or carried the ball hold_carry m: time to let go."""
        held = self.held
        if held is None:
            return False
        held.update(world)
        return world.time - held.since > self.params.holding_limit or held.carried > self.params.hold_carry


class HoldingAction(HoldAware):
    """An action with the ball at the chest (align, dribble; the grab once the ball reaches the chin): it halts with
    HOLD_LIMIT once the hold is held_too_long, well within the referee's ball-holding call (3 s, 0.5 m). Align and
    dribble hold from their start unless the role tells them the hold began before (at the grab)."""

    holds_from_start = True  # the hold begins when the action does (the grab: when the ball reaches the chin)

    def step(self, world: WorldModel, skills: BasicSkills) -> Step:
        if self.started is None and self.holds_from_start:
            self.begin_hold(world)
        if self.held_too_long(world):
            return Cause.HOLD_LIMIT
        return super().step(world, skills)
