"""The simulator fitness: an individual walks on a simulated robot, driven by the player's own motion engine.

This is where station joins the two halves the dependency rule keeps apart: sim.training_supervisor
supervises the tries (placement, MOTIONTIME, NUMOFTRY, the trimmed mean), and the walker is the player's
MotionManager with the candidate's parameters (station.player_controllers.MotionController), asked to
walk straight ahead at `forward` m/s (the report's simulator experiment: "the robot moves only forward
with maximum value"); the candidate's max_forward is raised to that speed, so the request is not cut.
The head is held still.

`SimWalkFitness` holds plain data only, so a process pool or Ray can ship it to a worker; calling
it with genes runs one whole trial there and returns a TrialResult.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from player.motion.special_actions import SpecialAction, load_actions
from player.motion.walk_params import WalkParams, params_from_mapping
from protocol.messages import HeadRequest, MotionRequest
from sim.training_supervisor import TrialResult, TrialSettings, TrialSupervisor
from station.player_controllers import MotionController
from station.training.walk_genes import decode

#: m/s, the walk request of a simulator trial (walk_params allows up to 0.5).
DEFAULT_FORWARD = 0.45
#: The head's pose during a trial (rad): looking ahead, still.
TRIAL_HEAD = HeadRequest(tilt=0.0, pan=0.0, nod=0.0, scan=False)

_ACTIONS: dict[str, SpecialAction] | None = None  # loaded once per process


def _actions() -> dict[str, SpecialAction]:
    global _ACTIONS
    if _ACTIONS is None:
        _ACTIONS = load_actions()
    return _ACTIONS


def trial_walker(params: WalkParams, forward: float) -> MotionController:
    """The player's MotionManager with `params`, walking straight ahead at `forward` m/s, the head still."""
    return MotionController(params, _actions(), MotionRequest(forward=forward, head=TRIAL_HEAD))


@dataclass(frozen=True)
class SimWalkFitness:
    """Fitness of genes named `names`, decoded onto `base` (plain walk parameters), in the simulator."""

    names: tuple[str, ...]
    base: dict[str, Any]  # WalkParams.values() of the parameters the genes are decoded onto
    settings: dict[str, Any] = field(default_factory=lambda: TrialSettings().to_plain())
    forward: float = DEFAULT_FORWARD

    @classmethod
    def create(
        cls, names: Sequence[str], base: WalkParams, settings: TrialSettings, forward: float = DEFAULT_FORWARD
    ) -> SimWalkFitness:
        return cls(tuple(names), base.values(), settings.to_plain(), float(forward))

    @property
    def trial_settings(self) -> TrialSettings:
        return TrialSettings.from_plain(self.settings)

    def params(self, genes: Sequence[float]) -> WalkParams:
        """The walk parameters the genes stand for (max_forward raised to the trial's speed)."""
        base = params_from_mapping(dict(self.base), "training base parameters")
        return decode(genes, self.names, base, max_forward=max(self.forward, base.max_forward))

    def __call__(self, genes: Sequence[float]) -> TrialResult:
        params = self.params(genes)
        return TrialSupervisor(self.trial_settings).run(lambda: trial_walker(params, self.forward))
