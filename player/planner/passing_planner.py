"""The passing challenge's planner (issue 17; `cerberus-player --planner passing`): the multi-layer planner with
every robot in the passer role (player/planner/roles/passer.py), telling its pass intent in its team messages.

The game states are the multi-layer planner's (stand before PLAYING, READY and SET as in a game); in PLAYING the
role is the passer's, whatever the auction would say, and the claim the mates hear carries the pass under way.
"""

from __future__ import annotations

from player.planner.inputs import PlannerInputs
from player.planner.planner import MultiLayerPlanner
from player.planner.roles.passer import Passer
from player.planner.roles.role import Role
from player.planner.team_view import Claim, MateState
from player.planner.world_model import WorldModel
from protocol.messages import MotionRequest


class PassingPlanner(MultiLayerPlanner):
    """Plays the passing challenge: the passer role in PLAYING, the pass intent in the claim."""

    _mates: tuple[MateState, ...] = ()

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        self._mates = inputs.mates
        if isinstance(self.role, Passer):
            self.role.mates = inputs.mates
        request = super().step(inputs)
        if isinstance(self.role, Passer):
            pass_to, x, y = self.role.intent(inputs.time)
            self.claim = Claim(Passer.name, pass_to=pass_to, pass_x=x, pass_y=y)
        return request

    def playing_role(self, inputs: PlannerInputs, world: WorldModel) -> str:
        return Passer.name

    def make_role(self, name: str) -> Role:
        role = super().make_role(name)
        if isinstance(role, Passer):
            role.mates = self._mates
        return role
