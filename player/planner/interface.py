"""The Planner interface: what the Core asks of any planner, once per camera frame.

Every planner satisfies it: the multi-layer planner (planner.py), StandAndScan, ScriptedRoute, the beacon
walk trials while one runs (player/motion/beacon_trials.py), and the station's own (the simple goalie, the
kick trial's, the localization runs' driver). The Core holds one at a time and swaps it with
`Core.swap_planner`, the one way to change it at run time.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from player.planner.inputs import PlannerInputs
from protocol.messages import HeadRequest, MotionRequest, PlannerState


@runtime_checkable
class Planner(Protocol):
    """step(PlannerInputs) -> MotionRequest, the head a station may hold, and the state the monitor shows."""

    #: The head: reading it gives the head request of the last frame; setting it (the Core does, for a station's
    #: set_head and head_scan commands) holds the head there when `scan` is off, and gives it back to the planner
    #: when `scan` is on. A planner may ignore it (the simple goalie does).
    head: HeadRequest

    @property
    def state(self) -> PlannerState | None:
        """What the planner monitor shows after the last frame (None: this planner keeps no state to show)."""
        ...

    def step(self, inputs: PlannerInputs) -> MotionRequest:
        """The motion request for this camera frame."""
        ...


def check_planner(planner: object) -> Planner:
    """`planner` itself if it has what a Planner has (TypeError naming what it lacks): checked where the Core
    takes one, not mid-game."""
    if not isinstance(planner, Planner):
        missing = [name for name in ("head", "state", "step") if not hasattr(planner, name)]
        raise TypeError(f"{type(planner).__name__} is not a Planner: it has no {', '.join(missing)}")
    return planner
