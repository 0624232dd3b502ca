"""The Action layer (report Sec. 5.1.3, Fig. 5.3): a series of operations with memory and a time limit.

Each frame an action either continues, giving the motion request for this frame, or halts, giving
the cause; the role decides from the cause what comes next. An action remembers what it has done
(when it started, what it saw) until it is reset; the factory resets it every time a role picks it,
so a reused action behaves as if it were new.
"""

from __future__ import annotations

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
