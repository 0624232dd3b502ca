"""The Role layer (report Sec. 5.1.2): a finite-state machine whose nodes are actions.

A role keeps its current action and passes each request on to it (chain of responsibility). When
the action halts, the role picks the next one from what halted and why (`next_action`), fetches it
with the action maker it was given (the factory's: reset, as if new) and passes the same request on
to it at once. A role may also stop an action on a condition of its own (`interrupt`: the goalie
leaves a ball that has gone up the field). Every halt is recorded as a Transition for the planner's
monitor.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from player.planner.actions.action import Action, Cause, Hold, HoldAware
from player.planner.basic_skills import BasicSkills
from player.planner.params import PlannerParams
from player.planner.world_model import WorldModel
from protocol.messages import MotionRequest

#: Makes the action of a name, reset as if new (PlanFactory.action): what a role fetches its actions with.
ActionMaker = Callable[[str], Action]

GRAB = "grab_ball"  # the action whose success puts the ball at the chest
HOLDS_ON = (Cause.SUCCESS, Cause.HOLD_LIMIT)  # halts after which the ball is still at the chin (until let go)
MAX_HALTS = 8  # per frame: more means actions that halt at once in a loop; the robot then stands this frame


@dataclass(frozen=True)
class Transition:
    """One halt: when, in which role, which action, why, and what came next."""

    time: float  # s
    role: str
    action: str
    cause: Cause
    next_action: str


class Role:
    """Base of every role: the initial action, the transitions (`next_action`), and `step`."""

    name: str = ""
    initial: str = ""

    def __init__(self, make_action: ActionMaker, params: PlannerParams) -> None:
        self.make_action = make_action
        self.params = params
        self.action: Action | None = None
        self.last_cause: Cause | None = None
        self.transitions: list[Transition] = []  # since the planner last collected them
        self.held: Hold | None = None  # the hold of the ball at the chin under way (from a grab on), None: none
        self.reset()

    def reset(self) -> None:
        """Start again from the initial action (fetched, and so reset, at the next step)."""
        self.action = None
        self.last_cause = None
        self.transitions = []
        self.held = None

    def next_action(self, halted: str, cause: Cause, world: WorldModel) -> str:
        """The name of the action that follows action `halted` having halted with `cause`."""
        raise NotImplementedError

    def entered(self, action: Action) -> None:
        """Called with each action the role starts (fresh from the action maker): a role may set it up."""

    def interrupt(self, current: str, world: WorldModel) -> str | None:
        """An action to switch to at once, stopping `current` (None: let it run). By default none."""
        return None

    def step(self, world: WorldModel, skills: BasicSkills) -> MotionRequest:
        """The request of this frame: the current action's, or its successor's when it halts."""
        if self.action is None:
            self.action = self.make_action(self.initial)
            self.entered(self.action)
        switch = self.interrupt(self.action.name, world)
        if switch is not None:
            self._switch(world, Cause.INTERRUPTED, switch)
        for _ in range(MAX_HALTS):
            assert self.action is not None
            out = self.action.step(world, skills)
            if isinstance(out, MotionRequest):
                return out
            self._switch(world, out, self.next_action(self.action.name, out, world))
        return skills.stand(skills.track_ball(world.ball))

    def _switch(self, world: WorldModel, cause: Cause, following: str) -> None:
        assert self.action is not None
        self.transitions.append(Transition(world.time, self.name, self.action.name, cause, following))
        self.last_cause = cause
        self._hold_clock(world, self.action, cause)
        self.action = self.make_action(following)
        if isinstance(self.action, HoldAware):
            self.action.hold(self.held)
        else:
            self.held = None
        self.entered(self.action)

    def _hold_clock(self, world: WorldModel, halted: Action, cause: Cause) -> None:
        """One hold runs from the ball reaching the chin in a grab (or its success) through the actions that follow
        with the ball there (align, dribble, a kick's set-up), so that together they let go within the limit: the
        referee's clock does not restart between them. A kick's halt, or any other, ends it."""
        if not isinstance(halted, HoldAware) or halted.ends_hold or cause not in HOLDS_ON:
            self.held = None
            return
        if halted.name == GRAB and cause is Cause.SUCCESS:
            halted.begin_hold(world)  # the ball is at the chest now, seen at the chin or not
        self.held = halted.held
