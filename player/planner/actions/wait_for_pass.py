"""Wait for a pass (issue 17): hold the player's spot on its side of the challenge's band, facing the ball.

Facing the ball matters: a passer does not pass to a mate that looks away (player/planner/passing.py). Halts with
BALL_NEAR when the ball lies on this player's side and it is the one to take it (the role's `mine`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from player.planner.actions.positioning import FieldPose, KeepPosition
from player.planner.challenge_band import home
from player.planner.world_model import WorldModel


class WaitForPass(KeepPosition):
    """At the player's home spot (player/planner/challenge_band.py), turned to the ball (or the band's middle)."""

    name = "wait_for_pass"

    def reset(self) -> None:
        super().reset()
        self.mine: Callable[[WorldModel], bool] = lambda world: False  # set by the role

    def target(self, world: WorldModel) -> FieldPose | None:
        x, y = home(world.number)
        ball = world.ball.field_position if world.ball is not None else None
        bx, by = ball if ball is not None else (0.0, 0.0)
        return x, y, math.atan2(by - y, bx - x)

    def ball_near(self, world: WorldModel) -> bool:
        return self.mine(world)
