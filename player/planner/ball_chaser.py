"""The `baseline` team's planner (issue 15): a ball chaser, with no roles and no team messages.

In PLAYING it searches the ball, walks to it (to a point behind it, on the line from the goal through it, as
the attacker does), takes it at the chest and kicks it straight ahead, towards the goal it faces, without
aligning or dribbling, and without turning to the goal in the kick's set-up (KickBall.aimed False, as
before the set-up held an aim); then after the ball again. It plays the other game states as the multi-layer planner
does (READY: to the kick-off position, SET: watch, INITIAL, FINISHED and penalised: stand) with the same
actions, basic skills and motion engine: it is the MultiLayerPlanner with one role in PLAYING, whatever its
number and whatever its mates do.
"""

from __future__ import annotations

from player.planner.actions.action import Action, Cause
from player.planner.actions.kick_ball import KickBall
from player.planner.head_tracking import HeadTracker
from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.planner import MultiLayerPlanner
from player.planner.roles.attacker import GRAB, KICK, Attacker
from player.planner.roles.role import Role
from player.planner.world_model import WorldModel


class Chaser(Attacker):
    """The attacker without aligning or dribbling: search ball -> go to ball -> grab -> kick, and after the ball
    again (a ball lost on the way: search)."""

    name = "chaser"

    def entered(self, action: Action) -> None:
        super().entered(action)
        if isinstance(action, KickBall):
            action.aimed = False  # as before the kick's set-up held an aim: the baseline kicks as it faces

    def next_action(self, halted: str, cause: Cause, world: WorldModel) -> str:
        if halted == GRAB and cause is Cause.SUCCESS:
            return KICK  # straight ahead: the approach from behind the ball faced the goal
        return super().next_action(halted, cause, world)


class BallChaser(MultiLayerPlanner):
    """The multi-layer planner whose only role in PLAYING is the Chaser (`cerberus-player --planner chaser`)."""

    def __init__(self, params: PlannerParams | None = None, tracker: HeadTracker | None = None) -> None:
        """As MultiLayerPlanner's."""
        super().__init__(params, tracker)
        self._chaser = Chaser(self.factory.action, self.params)

    def playing_role(self, inputs: PlannerInputs, world: WorldModel) -> str:
        return Chaser.name  # no auction, no claim: it tells its mates nothing

    def make_role(self, name: str) -> Role:
        if name != Chaser.name:
            return super().make_role(name)
        self._chaser.reset()
        return self._chaser
