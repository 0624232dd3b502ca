"""The roles that hold a place and play the ball from it: the defender, the goalie and the supporter.

They are one state machine (TableRole): hold the home action (a positioning action, actions/positioning.py)
until it halts, then follow the role's table (RoleTable) from what halted and why; an action the table does
not list leads home. Where they differ is data:

- the goalie: stay between the ball and our goal, and step into a shot's way (GuardGoal); clear a ball that
  comes near (go to it, grab, kick), and leave one that is far from our goal to the others;
- the defender: hold a place between the ball and our goal; clear a ball that comes near in our half, and
  leave one that has gone up the field or away to the others;
- the supporter: follow the play in a passing lane ahead of the ball and to its side, closing in on a scrum
  to take a loose ball (SupportPosition), ready to take over; search a lost ball.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from player.planner.actions.action import Action, Cause
from player.planner.actions.kick_ball import KickBall
from player.planner.actions.positioning import goalies_ball, shot_at_goal
from player.planner.params import PlannerParams
from player.planner.roles.role import ActionMaker, Role
from player.planner.world_model import WorldModel

GO, GRAB, KICK, RELEASE, SEARCH = "go_to_ball", "grab_ball", "kick_ball", "release_ball", "search_ball"
CHASE = (GO, GRAB)  # the actions after the ball, which a role stops when it leaves the ball to the others
GOALIE_LEAVE = 0.45  # m: the ball this much beyond the goalie's zone (goalies_ball) is left to the others
GOALIE_LEAVE_SIDE = 0.15  # m: sideways, where that zone is narrower: beyond the area's side is the field players'
DEFENDER_LEAVE = 2.0  # the ball this many clear distances away, or in the opponent half, is left to the others


@dataclass(frozen=True)
class Next:
    """Where a halted action leads: `by_cause` for the causes listed, `otherwise` for any other."""

    otherwise: str
    by_cause: Mapping[Cause, str]


@dataclass(frozen=True)
class RoleTable:
    """What one table-driven role is: its name, its home action, its transitions, and when it leaves the ball."""

    name: str
    home: str
    #: halted action -> where it leads; an action not listed leads home
    transitions: Mapping[str, Next]
    #: Whether the ball, while the role goes to it or grabs it (CHASE), is the others' now: the role goes home.
    #: None: it never leaves a ball.
    leaves_ball: Callable[[WorldModel, PlannerParams], bool] | None = None
    #: Whether its kicks hold the aim at the opponent goal in their set-up (KickBall.aimed); a clear does not
    aims_kicks: bool = True


class TableRole(Role):
    """A role played from its RoleTable."""

    def __init__(self, table: RoleTable, make_action: ActionMaker, params: PlannerParams) -> None:
        self.table = table
        self.name = table.name
        self.initial = table.home
        super().__init__(make_action, params)

    def next_action(self, halted: str, cause: Cause, world: WorldModel) -> str:
        step = self.table.transitions.get(halted)
        if step is None:
            return self.table.home
        return step.by_cause.get(cause, step.otherwise)

    def entered(self, action: Action) -> None:
        if isinstance(action, KickBall):
            action.aimed = self.table.aims_kicks

    def interrupt(self, current: str, world: WorldModel) -> str | None:
        leaves = self.table.leaves_ball
        if leaves is None or current not in CHASE:
            return None
        return self.table.home if leaves(world, self.params) else None


def clears_the_ball(home: str) -> dict[str, Next]:
    """Home until the ball comes near, then go to it, grab it and kick it away at once (no aligning in front of
    our goal, and a kick not aimed: the table's aims_kicks False); home again after the kick or any failure. A
    kick's set-up that ran out of time (TIMEOUT: no kick played) goes to the ball afresh; one that could not get
    the ball off the chin (HOLD_LIMIT) lets go (release_ball) before it goes home."""
    return {
        home: Next(home, {Cause.BALL_NEAR: GO}),
        GO: Next(home, {Cause.SUCCESS: GRAB}),
        GRAB: Next(home, {Cause.SUCCESS: KICK}),
        KICK: Next(home, {Cause.TIMEOUT: GO, Cause.HOLD_LIMIT: RELEASE}),
    }


def goalie_leaves(world: WorldModel, params: PlannerParams) -> bool:
    """The goalie leaves a ball it does not see on the field, or one GOALIE_LEAVE beyond the zone it clears
    (GOALIE_LEAVE_SIDE beside it); and it goes home to block a shot at our goal (positioning.shot_at_goal, the
    field frame's test only: My Environment's velocity of the still ball it chases, turning, swings faster towards
    it than SHOT_SPEED): in the bench a goalie walking out to a ball lying in its zone let the shot from there pass
    it."""
    ball = world.ball
    if ball is None or ball.field_position is None or shot_at_goal(world):
        return True
    return not goalies_ball(ball.field_position, params, GOALIE_LEAVE, GOALIE_LEAVE_SIDE)


def defender_leaves(world: WorldModel, params: PlannerParams) -> bool:
    """The defender leaves a ball it does not see, one up the field, or one DEFENDER_LEAVE clear distances away."""
    ball = world.ball
    if ball is None:
        return True
    upfield = ball.field_position is not None and ball.field_position[0] > 0.0
    return upfield or ball.distance > DEFENDER_LEAVE * params.defender_clear_distance


GOALIE = RoleTable("goalie", "guard_goal", clears_the_ball("guard_goal"), goalie_leaves, aims_kicks=False)
DEFENDER = RoleTable(
    "defender", "defend_position", clears_the_ball("defend_position"), defender_leaves, aims_kicks=False
)
SUPPORTER = RoleTable(
    "supporter",
    "support_position",
    {
        "support_position": Next("support_position", {Cause.BALL_LOST: SEARCH}),
        SEARCH: Next(SEARCH, {Cause.SUCCESS: "support_position"}),
    },
)
