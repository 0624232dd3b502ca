"""The simplest planner (`--planner stand`): the robot stands and scans with its head, or holds a given head pose."""

from __future__ import annotations

from player.planner.inputs import PlannerInputs
from protocol.messages import HeadRequest, MotionRequest, PlannerState


class StandAndScan:
    """Stands in every game state; scans the field with the head unless told where to look."""

    def __init__(self) -> None:
        self.head: HeadRequest = HeadRequest(scan=True)
        self.state: PlannerState | None = None  # nothing for the planner monitor

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        """The motion request for this camera frame."""
        if inputs.game.penalty != "NONE":
            return MotionRequest(head=HeadRequest(), special_action="stand")  # a penalised robot stands still
        return MotionRequest(head=self.head, special_action="stand")
