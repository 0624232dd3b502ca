"""The new-goal challenge's planner (issue 17; `cerberus-player --planner new-goal`): the multi-layer planner's
attacker, always (report Sec. 7.2.3: "very similar to that of primary attacker"), aiming finer and shooting from
nearer. The new goal's mouth is as wide as a goal's, but a ball beside it rolls on past the posts instead of into
the net's side walls, and a kick's direction is good to a few degrees (its kick model): so the turn with the ball
must bring the goal's middle within NEW_GOAL_ALIGN, and the kick comes from within NEW_GOAL_KICK_RANGE.
"""

from __future__ import annotations

import dataclasses

from player.planner.head_tracking import HeadTracker
from player.planner.inputs import PlannerInputs
from player.planner.params import PlannerParams
from player.planner.planner import MultiLayerPlanner
from player.planner.roles.attacker import Attacker
from player.planner.world_model import WorldModel

NEW_GOAL_ALIGN = 0.06  # rad: aligned when the goal's middle is this close ahead (the game's: 0.15)
NEW_GOAL_KICK_RANGE = 1.0  # m: kick from this near the goal (the game's: 1.5), else dribble nearer first


class NewGoalPlanner(MultiLayerPlanner):
    """The attacker in PLAYING whatever the player number, with a finer aim (NEW_GOAL_ALIGN, NEW_GOAL_KICK_RANGE)."""

    def __init__(self, params: PlannerParams | None = None, tracker: HeadTracker | None = None) -> None:
        base = params if params is not None else PlannerParams.load()
        super().__init__(
            dataclasses.replace(base, align_tolerance=NEW_GOAL_ALIGN, kick_range=NEW_GOAL_KICK_RANGE), tracker
        )

    def playing_role(self, inputs: PlannerInputs, world: WorldModel) -> str:
        return Attacker.name
