"""The attacker (report Fig. 5.2): search ball -> go to ball -> grab -> align to goal -> kick.

A ball lost on the way starts a new search. A hold (align, then dribble) is bounded by the holding limit
(within the league's 3 s, counted from the grab): past it the ball is kicked if the goal is nearly ahead (the
kick's set-up backs off the ball first, which ends the hold), else let go (release_ball: a step back) and
approached afresh. Our
addition: a goal farther than kick_range is dribbled towards first (a kick's direction is good to a
few degrees, so a far goal is easily missed), and once a kick has missed (the ball still at the
robot's feet) the attacker dribbles all the way in.
"""

from __future__ import annotations

from player.planner.actions.action import Action, Cause
from player.planner.actions.dribble import Dribble
from player.planner.roles.role import Role
from player.planner.world_model import WorldModel

SEARCH, GO, GRAB, ALIGN, DRIBBLE, KICK, RELEASE = (
    "search_ball",
    "go_to_ball",
    "grab_ball",
    "align_to_goal",
    "dribble",
    "kick_ball",
    "release_ball",
)


class Attacker(Role):
    """Scores goals."""

    name = "attacker"
    initial = SEARCH

    def reset(self) -> None:
        super().reset()
        self.kick_missed = False  # memory: a kick left the ball where it was

    def entered(self, action: Action) -> None:
        if isinstance(action, Dribble) and self.kick_missed:
            action.stop_distance = 0.0  # into the goal

    def next_action(self, halted: str, cause: Cause, world: WorldModel) -> str:
        if cause is Cause.BALL_LOST:
            return SEARCH
        if cause is Cause.HOLD_LIMIT:  # grab, align or dribble: let go, by a kick if the goal is nearly ahead
            bearing = world.goal_bearing()
            aligned = bearing is not None and abs(bearing) <= self.params.kick_anyway
            kick = aligned and self.params.kick_action and not self.kick_missed and halted != KICK
            return KICK if kick else RELEASE  # a kick's set-up past the let-go's deadline: let go outright
        if halted == SEARCH:
            return GO if cause is Cause.SUCCESS else SEARCH
        if halted == GO:
            return GRAB if cause is Cause.SUCCESS else SEARCH
        if halted == GRAB:
            return ALIGN if cause is Cause.SUCCESS else GO
        if halted == ALIGN:
            return self.shoot_or_dribble(world) if cause is Cause.SUCCESS else GO
        if halted == DRIBBLE:
            return KICK if cause is Cause.SUCCESS else GO
        if halted == RELEASE:
            return GO
        if cause is Cause.FAILED:  # the kick missed: the ball is still here
            self.kick_missed = True
            return GO
        return GO  # after the kick: after the ball

    def shoot_or_dribble(self, world: WorldModel) -> str:
        """Kick when the goal is within kick range (a kick configured, none missed yet), else dribble towards it."""
        p = self.params
        goal = world.target_goal
        near = goal is not None and (goal[0] ** 2 + goal[1] ** 2) ** 0.5 <= p.kick_range
        return KICK if p.kick_action and near and not self.kick_missed else DRIBBLE
