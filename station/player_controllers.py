"""The player's parts as sim.harness Controllers: its motion engine alone, or its whole Core.

Here station joins the two halves the dependency rule keeps apart (sim imports protocol only, player
knows no simulator): sim.harness runs the lockstep loop on a SimBody, these wrap what the player runs.

- MotionController: the MotionManager following one MotionRequest (a walk, a special action, standing),
  with no camera, vision or planner: the walk's tests, benches, calibration and gait training.
- CoreController: the whole Core (vision or a percept stand-in, My Environment, localization, the planner,
  motion), as in a game. The Core reads and writes a Body of its own; here that Body is a relay that hands
  it the frame the harness read and keeps the targets it wrote, so the Core runs unchanged.
"""

from __future__ import annotations

from player.communication import Communication
from player.core import Core
from player.motion.manager import MotionManager
from player.motion.special_actions import SpecialAction
from player.motion.walk_params import WalkParams
from player.planner.interface import Planner
from protocol import field
from protocol.messages import HeadRequest, JointTargets, MotionRequest, SensorFrame
from protocol.robot import CAMERA_FPS
from sim.body import SimBody

CAMERA_PERIOD = 1.0 / CAMERA_FPS  # s: a controller answers a frame with the targets up to the next one
#: Standing still, the head looking ahead: what a MotionController does until asked otherwise.
STAND = MotionRequest(head=HeadRequest(), special_action="stand")


class MotionController:
    """The player's MotionManager driving the body: `request` every frame (default: stand)."""

    def __init__(
        self,
        params: WalkParams | None = None,
        actions: dict[str, SpecialAction] | None = None,
        request: MotionRequest = STAND,
    ) -> None:
        self.motion = MotionManager(params=params, actions=actions)
        self.request = request

    def start(self, frame: SensorFrame) -> None:
        """Start afresh from the measured joints: the walk standing on its neutral points, no action under way."""
        self.motion.reset()
        self.motion.sync(frame.time, frame.joints)

    def step(self, frame: SensorFrame) -> JointTargets:
        """Observe the frame (time, the accelerometer's falls), and the rows up to the next camera frame."""
        self.motion.observe(frame)
        return self.motion.step(self.request, frame.time + CAMERA_PERIOD)


class _Relay:
    """The Core's Body under a harness: `read` is the frame the harness read, `write` the real body's (inside
    the Core's contained write stage, so a write the body refuses is a crash report, not the end of the run)."""

    def __init__(self, body: SimBody) -> None:
        self.body = body
        self.frame: SensorFrame | None = None

    def read(self) -> SensorFrame:
        assert self.frame is not None, "the harness gives the frame before the Core reads it"
        return self.frame

    def write(self, targets: JointTargets) -> None:
        self.body.write(targets)

    def close(self) -> None:
        """The harness owns the real body."""


class CoreController:
    """A whole player, the Core, driving `body` (the harness's); `core` is the Core (its modules, its planner, its
    motion). Use it in a Harness with `answer_last=True`, as the Core's own loop answers every frame it reads."""

    def __init__(
        self,
        body: SimBody,
        *,
        planner: Planner | None = None,
        communication: Communication | None = None,
        defend: str = field.YELLOW,
    ) -> None:
        """`planner`, `communication`, `defend`: as for player.core.Core (default: stand and scan, no
        GameController, defending the yellow goal)."""
        self._relay = _Relay(body)
        self.core = Core(self._relay, planner=planner, communication=communication, defend=defend)

    def start(self, frame: SensorFrame) -> None:
        """After a placement: the motion engine starts again from the measured joints (on the first frame, the
        Core does so anyway)."""
        self.core.resync_motion()

    def step(self, frame: SensorFrame) -> None:
        """One frame of the Core, which writes its targets to the body itself (nothing for the harness to write)."""
        self._relay.frame = frame
        self.core.step()
