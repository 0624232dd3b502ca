"""The factory of roles and actions (report Sec. 5.1.3, Factory pattern): each is made once, reset on reuse.

Switching actions every few frames would otherwise allocate and free objects all the time; here a
role or action is created the first time it is asked for and kept, and every later request hands
back the same object reset, "as if it were newly generated".
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import TypeVar

from player.planner.actions.action import Action
from player.planner.actions.align_to_goal import AlignToGoal
from player.planner.actions.dribble import Dribble
from player.planner.actions.go_to_ball import GoToBall
from player.planner.actions.grab_ball import GrabBall
from player.planner.actions.kick_ball import KickBall
from player.planner.actions.positioning import DefendPosition, GoToKickoff, GuardGoal, SupportPosition
from player.planner.actions.receive_pass import ReceivePass
from player.planner.actions.release_ball import ReleaseBall
from player.planner.actions.search_ball import SearchBall
from player.planner.actions.stand import Stand
from player.planner.actions.wait_for_pass import WaitForPass
from player.planner.actions.watch_ball import WatchBall
from player.planner.params import PlannerParams
from player.planner.roles.attacker import Attacker
from player.planner.roles.game_states import Ready, Set, Standing
from player.planner.roles.passer import Passer
from player.planner.roles.passing_attacker import PassingAttacker
from player.planner.roles.role import ActionMaker, Role
from player.planner.roles.table_role import DEFENDER, GOALIE, SUPPORTER, TableRole

ACTIONS: dict[str, type[Action]] = {
    a.name: a
    for a in (
        Stand,
        WatchBall,
        GoToKickoff,
        SearchBall,
        GoToBall,
        GrabBall,
        AlignToGoal,
        Dribble,
        KickBall,
        GuardGoal,
        DefendPosition,
        SupportPosition,
        ReleaseBall,
        ReceivePass,
        WaitForPass,  # the passing challenge's (issue 17)
    )
}
#: A role's maker: given the action maker (the factory's `action`) and the parameters, the role.
RoleMaker = Callable[[ActionMaker, PlannerParams], Role]
ROLES: dict[str, RoleMaker] = {
    Attacker.name: PassingAttacker,  # the attacker, passing in games when planner.toml's passing is on (issue 17)
    **{table.name: partial(TableRole, table) for table in (GOALIE, DEFENDER, SUPPORTER)},
    **{r.name: r for r in (Standing, Ready, Set)},
    Passer.name: Passer,  # the passing challenge's (issue 17)
}
T = TypeVar("T")


class PlanFactory:
    """Hands out roles and actions by name: created on first request, the same object reset afterwards."""

    def __init__(self, params: PlannerParams) -> None:
        self.params = params
        self._actions: dict[str, Action] = {}
        self._roles: dict[str, Role] = {}
        self.created = 0  # objects made so far (for tests and the curious)

    def action(self, name: str) -> Action:
        """Action `name`, reset (ValueError for an unknown name)."""
        made = self._actions.get(name)
        if made is None:
            made = self._actions[name] = _make(ACTIONS, name, "action")(self.params)
            self.created += 1
        made.reset()
        return made

    def role(self, name: str) -> Role:
        """Role `name`, reset (ValueError for an unknown name)."""
        made = self._roles.get(name)
        if made is None:
            made = self._roles[name] = _make(ROLES, name, "role")(self.action, self.params)
            self.created += 1
        made.reset()
        return made


def _make(table: dict[str, T], name: str, what: str) -> T:
    maker = table.get(name)
    if maker is None:
        raise ValueError(f"no {what} named {name!r}; {what}s: {', '.join(table)}")
    return maker
